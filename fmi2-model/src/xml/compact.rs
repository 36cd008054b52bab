//! The compact tree behind most [`View`](super::View)s: a few integers per element and per
//! attribute, offsets into the text, instead of roxmltree's DOM (about four times the
//! text: for a network FMU of 10 000 agents, whose modelDescription.xml is 57 MB, that was
//! the run's peak memory).
//!
//! quick-xml cuts the text into markup and text; every piece is then checked here against
//! the grammar roxmltree applies, because quick-xml checks much less (names, `<` and `&` in
//! attribute values, `--` in comments, duplicate attributes, what lies outside the root…).
//! Only a conservative subset of XML is read this way: no DOCTYPE (so no entities but the
//! five predefined ones), no processing instructions, ASCII names, namespaces declared
//! with a prefix on the root element only (`xmlns:xsi="…"`, which most modelDescription.xml
//! carry) and no default namespace. Whatever falls outside it, or is not surely well-formed,
//! makes [`Tree::read`] return `None`, and the caller reads the file with roxmltree, which
//! then accepts it or names the error, exactly as it did before this tree existed. So this
//! reader only ever accepts what roxmltree accepts, and must then show the same elements,
//! names, attributes, values, texts and lines: `tests::xml` compares the two.
//!
//! Values and texts are decoded as roxmltree decodes them (its `normalize_attribute` and
//! `process_text`, quirks included), since the point is to see exactly what it shows.

use quick_xml::events::Event;
use quick_xml::Reader;

/// No element (no first child, no next sibling).
const NONE: u32 = u32::MAX;

const NS_XML_URI: &str = "http://www.w3.org/XML/1998/namespace";
const NS_XMLNS_URI: &str = "http://www.w3.org/2000/xmlns/";

/// One element: byte offsets into the text and indices into the tree's vectors.
#[derive(Clone, Copy)]
struct El {
    /// Its `<`.
    start: u32,
    /// Just after its start tag (for an empty element, its end).
    content: u32,
    /// Its end tag's `<` (for an empty element, its end).
    close: u32,
    /// Just after its last byte.
    end: u32,
    first_child: u32,
    next_sibling: u32,
    /// Its first attribute; its attributes end where the next element's begin, since
    /// elements are numbered in the order their start tags come.
    attrs: u32,
}

/// One attribute (namespace declarations are not kept as attributes).
#[derive(Clone, Copy)]
struct At {
    /// Offset of its name as written.
    name: u32,
    /// Offset and length of its value: in the text when it needed no change, else in the
    /// tree's buffer of decoded values.
    value: u32,
    value_len: u32,
    name_len: u16,
    decoded: bool,
    /// Whether its name has a prefix.
    prefixed: bool,
}

/// A document read into the compact form.
pub(super) struct Tree<'a> {
    xml: &'a str,
    els: Vec<El>,
    ats: Vec<At>,
    /// The values that unescaping or normalisation changed, one after another.
    decoded: String,
    /// The root's namespace declarations: (prefix, URI).
    ns: Vec<(&'a str, &'a str)>,
}

/// One element of a [`Tree`].
pub(super) type Id = u32;

/// An attribute as the view shows it: qualified name, local name, namespace, value, and
/// the offset of its name.
pub(super) type AttrParts<'a> = (&'a str, &'a str, Option<&'a str>, &'a str, usize);

impl<'a> Tree<'a> {
    /// Reads `xml`, or `None` if it lies outside the subset or might not be well-formed.
    pub(super) fn read(xml: &'a str) -> Option<Tree<'a>> {
        // offsets are u32
        if xml.len() >= NONE as usize {
            return None;
        }
        let (opens, equals) = prescan(xml)?;
        // roxmltree skips a UTF-8 byte order mark; quick-xml would too, but then its
        // positions would not be offsets into `xml`
        let base = if xml.starts_with('\u{feff}') { 3 } else { 0 };
        let mut reader = Reader::from_str(&xml[base..]);
        let config = reader.config_mut();
        // every byte must come in some event, at its place, for the checks below
        config.trim_text(false);
        config.expand_empty_elements = false;
        // checked here, more strictly
        config.check_end_names = false;
        config.check_comments = false;

        let mut tree = Tree {
            xml,
            // as roxmltree does: a guess from the bytes, so that the vectors do not grow by
            // doubling (which would briefly hold three times the need)
            els: Vec::with_capacity(opens),
            ats: Vec::with_capacity(equals.min(xml.len() / 5)),
            decoded: String::new(),
            ns: Vec::new(),
        };
        let mut decoded = Vec::new();
        // the open elements, each with its last child so far
        let mut stack: Vec<(Id, Id)> = Vec::new();
        let mut root_done = false;
        let mut pos = base;
        let mut first = true;
        let mut after_text = false;
        loop {
            let event = reader.read_event().ok()?;
            let end = base + usize::try_from(reader.buffer_position()).ok()?;
            let raw = xml.get(pos..end)?;
            let is_text = matches!(event, Event::Text(_));
            match event {
                Event::Eof => {
                    let done = raw.is_empty() && end == xml.len() && root_done && stack.is_empty();
                    if !done {
                        return None;
                    }
                    break;
                }
                Event::Decl(_) => {
                    if !first || !declaration(raw.as_bytes()) {
                        return None;
                    }
                }
                Event::Comment(_) => comment(raw)?,
                Event::Text(_) => {
                    // two text events in a row: not how roxmltree would cut the text
                    if after_text {
                        return None;
                    }
                    if stack.is_empty() {
                        // outside the root: white space only
                        if !raw.bytes().all(is_space) {
                            return None;
                        }
                    } else {
                        text(raw)?;
                    }
                }
                Event::CData(_) => {
                    let inner = raw.strip_prefix("<![CDATA[")?.strip_suffix("]]>")?;
                    if stack.is_empty() || inner.contains("]]>") {
                        return None;
                    }
                }
                Event::Start(_) | Event::Empty(_) => {
                    if root_done {
                        return None;
                    }
                    let empty = matches!(event, Event::Empty(_));
                    let id = u32::try_from(tree.els.len()).ok().filter(|&id| id != NONE)?;
                    let attrs = u32::try_from(tree.ats.len()).ok()?;
                    if tree.start_tag(raw, pos, stack.is_empty(), &mut decoded)? != empty {
                        return None;
                    }
                    let (start, end) = (pos as u32, end as u32);
                    tree.els.push(El {
                        start,
                        content: end,
                        close: end,
                        end,
                        first_child: NONE,
                        next_sibling: NONE,
                        attrs,
                    });
                    if let Some((parent, last)) = stack.last_mut() {
                        if *last == NONE {
                            tree.els[*parent as usize].first_child = id;
                        } else {
                            tree.els[*last as usize].next_sibling = id;
                        }
                        *last = id;
                    }
                    if empty {
                        root_done = stack.is_empty();
                    } else {
                        stack.push((id, NONE));
                    }
                }
                Event::End(_) => {
                    let (id, _) = stack.pop()?;
                    let qname = tree.qname(id);
                    let rest = raw.strip_prefix("</")?.strip_prefix(qname)?.strip_suffix('>')?;
                    if !rest.bytes().all(is_space) {
                        return None;
                    }
                    let el = &mut tree.els[id as usize];
                    el.close = pos as u32;
                    el.end = end as u32;
                    root_done = stack.is_empty();
                }
                Event::PI(_) | Event::DocType(_) => return None,
            }
            first = false;
            after_text = is_text;
            pos = end;
        }
        tree.decoded = String::from_utf8(decoded).ok()?;
        tree.els.shrink_to_fit();
        tree.ats.shrink_to_fit();
        Some(tree)
    }

    /// Checks the start tag `raw` at `at` and pushes its attributes; whether it is the tag
    /// of an empty element (`/>`).
    fn start_tag(&mut self, raw: &'a str, at: usize, root: bool, decoded: &mut Vec<u8>) -> Option<bool> {
        let b = raw.as_bytes();
        let mut i = 1;
        qname(b, &mut i)?;
        let first = self.ats.len();
        let empty = loop {
            let spaced = skip_spaces(b, &mut i);
            match *b.get(i)? {
                b'/' if &b[i..] == b"/>" => break true,
                b'>' if i + 1 == b.len() => break false,
                b'/' | b'>' => return None,
                _ => {}
            }
            // an attribute must follow white space
            if !spaced {
                return None;
            }
            let name_start = i;
            qname(b, &mut i)?;
            let name = &raw[name_start..i];
            skip_spaces(b, &mut i);
            if b.get(i) != Some(&b'=') {
                return None;
            }
            i += 1;
            skip_spaces(b, &mut i);
            let quote = *b.get(i).filter(|&&q| q == b'"' || q == b'\'')?;
            i += 1;
            let value_start = i;
            // one pass finds the closing quote and whether the value needs a closer look
            let mut special = false;
            i += b[i..].iter().position(|&c| {
                special |= matches!(c, b'<' | b'&' | b'\t' | b'\n' | b'\r');
                c == quote
            })?;
            let value = &raw[value_start..i];
            i += 1;
            if special && value.contains('<') {
                return None;
            }
            if name == "xmlns" {
                // a default namespace: not in the subset
                return None;
            }
            if let Some(prefix) = name.strip_prefix("xmlns:") {
                // a prefix declared on the root only, to a plain URI roxmltree takes as is
                let plain =
                    !value.is_empty() && !value.bytes().any(|c| matches!(c, b'&' | b'\t' | b'\n' | b'\r'));
                let reserved =
                    matches!(prefix, "xml" | "xmlns") || matches!(value, NS_XML_URI | NS_XMLNS_URI);
                if !root || !plain || reserved || self.ns.iter().any(|(p, _)| *p == prefix) {
                    return None;
                }
                self.ns.push((prefix, value));
                continue;
            }
            let changed = if special {
                normalised(value.as_bytes(), decoded)?
            } else {
                None
            };
            let (value, value_len, is_decoded) = match changed {
                Some(from) => (from, decoded.len() - from, true),
                None => (at + value_start, value.len(), false),
            };
            self.ats.push(At {
                name: u32::try_from(at + name_start).ok()?,
                value: u32::try_from(value).ok()?,
                value_len: u32::try_from(value_len).ok()?,
                name_len: u16::try_from(name.len()).ok()?,
                decoded: is_decoded,
                prefixed: name.contains(':'),
            });
        };
        // the prefixes, now that the root's declarations are all known (roxmltree, too,
        // resolves them at the end of the tag), and no attribute twice
        let el_name = &raw[1..name_end(b, 1)];
        self.resolve(el_name)?;
        let own = &self.ats[first..];
        if own.len() > 256 {
            return None;
        }
        let qnames = || own.iter().map(|a| self.at_qname(a));
        if own.iter().all(|a| !a.prefixed) {
            // no prefix (most tags): a duplicate has the same name as written
            for (k, q) in qnames().enumerate() {
                if qnames().take(k).any(|o| o == q) {
                    return None;
                }
            }
        } else {
            for (k, a) in own.iter().enumerate() {
                let (qname, local, ns) = self.at_name(a);
                // `xml:` would be the predefined namespace, another an undeclared one:
                // neither in the subset
                if qname.contains(':') && (qname.starts_with("xml:") || ns.is_none()) {
                    return None;
                }
                if own[..k].iter().any(|o| {
                    let (_, l, n) = self.at_name(o);
                    l == local && n == ns
                }) {
                    return None;
                }
            }
        }
        Some(empty)
    }

    /// The local name and namespace of `qname`, or `None` for a prefix not declared.
    fn resolve(&self, qname: &'a str) -> Option<(&'a str, Option<&'a str>)> {
        match qname.split_once(':') {
            None => Some((qname, None)),
            Some((prefix, local)) => {
                let uri = self.ns.iter().find(|(p, _)| *p == prefix)?.1;
                Some((local, Some(uri)))
            }
        }
    }

    /// The local name and namespace of the name as written `qname` of an element or
    /// attribute of the tree (an undeclared prefix gives no namespace, but `read` has
    /// refused such a document).
    fn names(&self, qname: &'a str) -> (&'a str, Option<&'a str>) {
        // no declaration (most files): `read` has refused every prefix
        if self.ns.is_empty() {
            return (qname, None);
        }
        self.resolve(qname).unwrap_or((qname, None))
    }

    /// The qualified name, local name and namespace of `a`.
    fn at_name(&self, a: &At) -> (&'a str, &'a str, Option<&'a str>) {
        let qname = self.at_qname(a);
        let (local, ns) = self.names(qname);
        (qname, local, ns)
    }

    /// The name of `a` as written.
    fn at_qname(&self, a: &At) -> &'a str {
        let start = a.name as usize;
        &self.xml[start..start + usize::from(a.name_len)]
    }

    /// The value of `a`.
    fn at_value(&'a self, a: &At) -> &'a str {
        let range = a.value as usize..(a.value + a.value_len) as usize;
        if a.decoded {
            &self.decoded[range]
        } else {
            &self.xml[range]
        }
    }

    /// The value of the unqualified attribute `name` of `id`.
    pub(super) fn attr_value(&'a self, id: Id, name: &str) -> Option<&'a str> {
        // an unqualified attribute is written without a prefix, and a local name has no
        // colon: comparing the names as written is enough, but for a `name` with a colon
        let range = self.attr_range(id);
        let xml = self.xml.as_bytes();
        let a = self.ats[range.start as usize..range.end as usize]
            .iter()
            .find(|a| {
                let start = a.name as usize;
                usize::from(a.name_len) == name.len()
                    && xml.get(start..start + name.len()) == Some(name.as_bytes())
            })?;
        (!a.prefixed).then(|| self.at_value(a))
    }

    /// The root element.
    pub(super) fn root(&self) -> Id {
        0
    }

    /// Offset of the `<` of `id`.
    pub(super) fn start(&self, id: Id) -> usize {
        self.els[id as usize].start as usize
    }

    /// The name of `id` as written.
    pub(super) fn qname(&self, id: Id) -> &'a str {
        let start = self.start(id) + 1;
        &self.xml[start..name_end(self.xml.as_bytes(), start)]
    }

    /// Local name and namespace of `id`.
    pub(super) fn name(&self, id: Id) -> (&'a str, Option<&'a str>) {
        self.names(self.qname(id))
    }

    /// The attributes of `id`, as indices.
    pub(super) fn attr_range(&self, id: Id) -> std::ops::Range<u32> {
        let start = self.els[id as usize].attrs;
        let end = self
            .els
            .get(id as usize + 1)
            .map_or(self.ats.len() as u32, |next| next.attrs);
        start..end
    }

    /// Attribute `k`.
    pub(super) fn attr(&'a self, k: u32) -> AttrParts<'a> {
        let a = &self.ats[k as usize];
        let (qname, local, ns) = self.at_name(a);
        (qname, local, ns, self.at_value(a), a.name as usize)
    }

    /// The first child of `id`.
    pub(super) fn first_child(&self, id: Id) -> Option<Id> {
        Some(self.els[id as usize].first_child).filter(|&c| c != NONE)
    }

    /// The next sibling of `id`.
    pub(super) fn next_sibling(&self, id: Id) -> Option<Id> {
        Some(self.els[id as usize].next_sibling).filter(|&c| c != NONE)
    }

    /// The text and CDATA directly inside `id`, concatenated, and the offset of the first
    /// of it that is not white space, as roxmltree's text nodes give them: a node is a run
    /// of text and CDATA between other nodes (elements, comments), its position that of
    /// its first piece; the offset is that of the first node whose text is not blank,
    /// moved past the white space its first piece starts with.
    pub(super) fn text(&self, id: Id) -> (String, Option<usize>) {
        let el = self.els[id as usize];
        let mut text = String::new();
        let mut offset = None;
        // the node being gathered: where its first piece starts and ends, and where its
        // text starts in `text`
        let mut node: Option<(usize, usize, usize)> = None;
        let mut finish = |node: &mut Option<(usize, usize, usize)>, text: &str| {
            if let Some((start, end, from)) = node.take() {
                if offset.is_none() && !text[from..].trim().is_empty() {
                    let raw = &self.xml[start..end];
                    offset = Some(start + raw.len() - raw.trim_start().len());
                }
            }
        };
        let mut gap = el.content as usize;
        let mut child = self.first_child(id);
        loop {
            let gap_end = child.map_or(el.close as usize, |c| self.start(c));
            let mut i = gap;
            while i < gap_end {
                let rest = &self.xml[i..gap_end];
                if let Some(inner) = rest.strip_prefix("<!--") {
                    finish(&mut node, &text);
                    i += 4 + inner.find("-->").map_or(inner.len(), |e| e + 3);
                    continue;
                }
                let from = text.len();
                let end = if let Some(inner) = rest.strip_prefix("<![CDATA[") {
                    let len = inner.find("]]>").unwrap_or(inner.len());
                    cdata_into(&inner[..len], &mut text);
                    i + 9 + len + 3
                } else {
                    let len = rest.find('<').unwrap_or(rest.len());
                    text_into(&rest[..len], &mut text);
                    i + len
                };
                if node.is_none() {
                    node = Some((i, end, from));
                }
                i = end;
            }
            let Some(c) = child else { break };
            finish(&mut node, &text);
            gap = self.els[c as usize].end as usize;
            child = self.next_sibling(c);
        }
        finish(&mut node, &text);
        (text, offset)
    }
}

/// `(number of '<' not followed by '/', number of '=')`, to size the vectors, or `None` if
/// the text holds a character XML 1.0 does not allow (roxmltree rejects most of them; the
/// others it might skip, so none is read here). Each pass is free of branches, so that it
/// runs on whole vectors of bytes.
fn prescan(xml: &str) -> Option<(usize, usize)> {
    let b = xml.as_bytes();
    let controls = b.iter().fold(false, |bad, &c| {
        bad | (c < 0x20 && c != b'\t' && c != b'\n' && c != b'\r')
    });
    // U+FFFE and U+FFFF start with 0xEF, which few texts hold
    if controls || (b.contains(&0xef) && (xml.contains('\u{fffe}') || xml.contains('\u{ffff}'))) {
        return None;
    }
    let opens = b
        .iter()
        .zip(&b[1.min(b.len())..])
        .map(|(&c, &next)| usize::from(c == b'<') & usize::from(next != b'/'))
        .sum::<usize>()
        + usize::from(b.last() == Some(&b'<'));
    let equals = b.iter().map(|&c| usize::from(c == b'=')).sum();
    Some((opens, equals))
}

/// Where the name that starts at `from` ends: at white space, `/` or `>` (the names read
/// here are ASCII).
fn name_end(b: &[u8], from: usize) -> usize {
    from + b[from..]
        .iter()
        .position(|&c| is_space(c) || c == b'/' || c == b'>')
        .unwrap_or(b.len() - from)
}

/// XML white space (`S`: not the other Unicode spaces).
fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r')
}

/// Skips white space at `*i`; whether there was some.
fn skip_spaces(b: &[u8], i: &mut usize) -> bool {
    let from = *i;
    while b.get(*i).copied().is_some_and(is_space) {
        *i += 1;
    }
    *i > from
}

/// An ASCII name without a colon at `*i` (the subset of XML names read here).
fn ncname(b: &[u8], i: &mut usize) -> Option<()> {
    if !b.get(*i)?.is_ascii_alphabetic() && b[*i] != b'_' {
        return None;
    }
    *i += 1;
    while b.get(*i).is_some_and(|&c| NAME_CHAR[usize::from(c)]) {
        *i += 1;
    }
    Some(())
}

/// The ASCII characters of names after the first: letters, digits, `_`, `-` and `.`.
static NAME_CHAR: [bool; 256] = {
    let mut table = [false; 256];
    let mut c = 0;
    while c < 256 {
        let b = c as u8;
        table[c] = b.is_ascii_alphanumeric() || b == b'_' || b == b'-' || b == b'.';
        c += 1;
    }
    table
};

/// A name with an optional prefix at `*i`.
fn qname(b: &[u8], i: &mut usize) -> Option<()> {
    ncname(b, i)?;
    if b.get(*i) == Some(&b':') {
        *i += 1;
        ncname(b, i)?;
    }
    Some(())
}

/// Whether `raw` is an XML declaration roxmltree surely accepts: `<?xml version="…"
/// encoding="…" standalone="…"?>`, the last two optional, plain values.
fn declaration(raw: &[u8]) -> bool {
    // roxmltree takes a declaration for one only after `<?xml ` with a space
    if !raw.starts_with(b"<?xml ") {
        return false;
    }
    let Some(b) = raw.strip_prefix(b"<?xml").and_then(|b| b.strip_suffix(b"?>")) else {
        return false;
    };
    let mut i = 0;
    let mut names = ["version", "encoding", "standalone"].into_iter().peekable();
    let mut seen_version = false;
    loop {
        let spaced = skip_spaces(b, &mut i);
        if i == b.len() {
            return seen_version;
        }
        if !spaced {
            return false;
        }
        let start = i;
        if ncname(b, &mut i).is_none() {
            return false;
        }
        let name = &b[start..i];
        // the names must come in this order, version first
        while names.peek().is_some_and(|n| n.as_bytes() != name) {
            if !seen_version {
                return false;
            }
            names.next();
        }
        if names.next().is_none() {
            return false;
        }
        seen_version = true;
        skip_spaces(b, &mut i);
        if b.get(i) != Some(&b'=') {
            return false;
        }
        i += 1;
        skip_spaces(b, &mut i);
        let Some(&quote) = b.get(i).filter(|&&q| q == b'"' || q == b'\'') else {
            return false;
        };
        i += 1;
        let from = i;
        while b
            .get(i)
            .is_some_and(|&c| c.is_ascii_alphanumeric() || matches!(c, b'.' | b'-' | b'_'))
        {
            i += 1;
        }
        if i == from || b.get(i) != Some(&quote) {
            return false;
        }
        i += 1;
    }
}

/// A comment roxmltree accepts: no `--` inside, not ending with `-`.
fn comment(raw: &str) -> Option<()> {
    let inner = raw.strip_prefix("<!--")?.strip_suffix("-->")?;
    (!inner.contains("--") && !inner.ends_with('-')).then_some(())
}

/// Text inside the root: no `<`, no `]]>`, and every `&` a reference read here.
fn text(raw: &str) -> Option<()> {
    // most text is the white space between tags
    if raw.bytes().all(is_space) {
        return Some(());
    }
    if raw.contains('<') || raw.contains("]]>") {
        return None;
    }
    references(raw.as_bytes())
}

/// Whether every `&` in `b` starts a reference [`reference`] reads.
fn references(b: &[u8]) -> Option<()> {
    let mut i = 0;
    while let Some(at) = b[i..].iter().position(|&c| c == b'&') {
        i += at;
        reference(b, &mut i)?;
    }
    Some(())
}

/// The character the reference at `*i` (its `&`) stands for, one of the five predefined
/// entities or a character reference to a character XML allows; `*i` moves past its `;`.
fn reference(b: &[u8], i: &mut usize) -> Option<char> {
    let rest = &b[*i + 1..];
    let semi = rest.iter().position(|&c| c == b';')?;
    let body = std::str::from_utf8(&rest[..semi]).ok()?;
    let c = match body {
        "quot" => '"',
        "amp" => '&',
        "apos" => '\'',
        "lt" => '<',
        "gt" => '>',
        _ => {
            let body = body.strip_prefix('#')?;
            let (digits, radix) = match body.strip_prefix('x') {
                Some(hex) if !hex.is_empty() && hex.bytes().all(|c| c.is_ascii_hexdigit()) => (hex, 16),
                None if !body.is_empty() && body.bytes().all(|c| c.is_ascii_digit()) => (body, 10),
                _ => return None,
            };
            let c = char::from_u32(u32::from_str_radix(digits, radix).ok()?)?;
            let allowed = if (c as u32) < 0x20 {
                matches!(c, '\t' | '\n' | '\r')
            } else {
                !matches!(c, '\u{fffe}' | '\u{ffff}')
            };
            if !allowed {
                return None;
            }
            c
        }
    };
    *i += semi + 2;
    Some(c)
}

/// Unescapes and normalises the attribute value `v` as roxmltree does (XML 1.0 §3.3.3:
/// each literal white-space character, and a CR LF pair, becomes a space; characters from
/// references are kept as they are) into `out`: `Some(Some(start))` where it begins there,
/// `Some(None)` if it needs no change, `None` if it holds a reference not read here.
fn normalised(v: &[u8], out: &mut Vec<u8>) -> Option<Option<usize>> {
    if !v.iter().any(|c| matches!(c, b'&' | b'\t' | b'\n' | b'\r')) {
        return Some(None);
    }
    let from = out.len();
    let mut i = 0;
    while i < v.len() {
        let c = v[i];
        if c == b'&' {
            let ch = reference(v, &mut i)?;
            out.extend_from_slice(ch.encode_utf8(&mut [0; 4]).as_bytes());
            continue;
        }
        i += 1;
        match c {
            b'\r' if v.get(i) == Some(&b'\n') => {}
            b'\n' | b'\r' | b'\t' => out.push(b' '),
            _ => out.push(c),
        }
    }
    Some(Some(from))
}

/// Appends the text `raw` (checked by [`text`]) decoded as roxmltree's `process_text`
/// decodes it: references replaced, line ends normalised to LF (XML 1.0 §2.11) except for
/// the byte right after a reference, which it keeps as it is.
fn text_into(raw: &str, out: &mut String) {
    let b = raw.as_bytes();
    if !b.iter().any(|&c| c == b'&' || c == b'\r') {
        out.push_str(raw);
        return;
    }
    // roxmltree's buffer is per piece: its look-back at a CR sees only this piece
    let mut buf: Vec<u8> = Vec::with_capacity(b.len());
    let mut as_is = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'&' {
            // `text` checked it; a reference it could not read would have sent the document
            // to roxmltree
            let ch = reference(b, &mut i).unwrap_or('\u{fffd}');
            buf.extend_from_slice(ch.encode_utf8(&mut [0; 4]).as_bytes());
            as_is = true;
            continue;
        }
        i += 1;
        let at_end = i == b.len();
        if as_is {
            buf.push(c);
            as_is = false;
        } else if buf.last() == Some(&b'\r') {
            let last = buf.len() - 1;
            buf[last] = b'\n';
            if at_end && c == b'\r' {
                buf.push(b'\n');
            } else if c != b'\n' {
                buf.push(c);
            }
        } else if at_end && c == b'\r' {
            buf.push(b'\n');
        } else {
            buf.push(c);
        }
    }
    out.push_str(&String::from_utf8_lossy(&buf));
}

/// Appends the CDATA content `inner` with its line ends normalised to LF.
fn cdata_into(inner: &str, out: &mut String) {
    let mut rest = inner;
    while let Some(cr) = rest.find('\r') {
        out.push_str(&rest[..cr]);
        out.push('\n');
        rest = rest[cr + 1..].strip_prefix('\n').unwrap_or(&rest[cr + 1..]);
    }
    out.push_str(rest);
}
