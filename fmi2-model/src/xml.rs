//! XML files as trees of elements that know their lines: the one XML reading layer of the
//! project, for modelDescription.xml (this crate and fmi3-model) and the SSP files
//! (`cosim::ssp`).
//!
//! Two ways to hold what is read, with 1-based lines:
//! * [`read_view`] lends a [`View`] of the document to a reader that is done with it before
//!   the text goes (modelDescription.xml). The view is over a compact tree of offsets into
//!   the text (`compact`: quick-xml cuts the text, every piece is checked there against
//!   roxmltree's grammar), about a fifth of the memory of roxmltree's DOM, which was the
//!   run's peak for a network FMU of 10 000 agents (a 57 MB file). That tree reads a
//!   conservative subset of XML (no DOCTYPE, no processing instructions, ASCII names,
//!   namespaces declared with a prefix on the root only); a file outside it, or that it is
//!   not sure is well-formed, is read by roxmltree as before, which accepts it or rejects it
//!   with its message. So what is accepted, what is shown and every error message are
//!   roxmltree's either way (`differential` tests the two against each other).
//! * [`read`] returns an owned [`Element`] tree that outlives the text (the SSP files, which
//!   the importer keeps), read by roxmltree.
//!
//! roxmltree (and the compact tree, as it does) checks well-formedness, resolves namespaces
//! and entities, normalises attribute values (XML 1.0 §3.3.3) and knows the position of
//! every element and attribute. Only XML that is not well-formed fails here: everything else
//! is for the reader to judge, so that one run reports every problem of a file.

mod compact;
#[cfg(test)]
mod differential;

use compact::Tree;
use roxmltree::{Document, ParsingOptions};

/// One element.
#[derive(Clone, Debug, Default)]
pub struct Element {
    /// Name as written, with its prefix (what messages show).
    pub qname: String,
    /// Local name.
    pub name: String,
    /// Namespace URI (`None`: no namespace).
    pub ns: Option<String>,
    /// 1-based line of its `<`.
    pub line: usize,
    /// Its attributes in document order; namespace declarations are not among them.
    pub attrs: Vec<Attr>,
    pub children: Vec<Element>,
    /// The text and CDATA directly inside it, concatenated.
    pub text: String,
    /// Line of the first text directly inside it that is not white space.
    pub text_line: Option<usize>,
}

/// One attribute, its value unescaped and normalised.
#[derive(Clone, Debug, Default)]
pub struct Attr {
    /// Name as written, with its prefix.
    pub qname: String,
    /// Local name.
    pub name: String,
    /// Namespace URI (`None`: an unqualified attribute).
    pub ns: Option<String>,
    pub value: String,
    /// 1-based line of its name.
    pub line: usize,
}

impl Element {
    /// Value of the unqualified attribute `name`.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|a| a.ns.is_none() && a.name == name)
            .map(|a| a.value.as_str())
    }

    /// Whether this element is `{ns}local`.
    pub fn is(&self, ns: &str, local: &str) -> bool {
        self.ns.as_deref() == Some(ns) && self.name == local
    }

    /// The children whose name as written is `qname` (for files without namespaces, such
    /// as modelDescription.xml).
    pub fn children_named<'a>(&'a self, qname: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.qname == qname)
    }

    /// The first child whose name as written is `qname`.
    pub fn child(&self, qname: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.qname == qname)
    }

    /// The children `{ns}local`, whatever prefix they are written with.
    pub fn children_in<'a>(&'a self, ns: &'a str, local: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.is(ns, local))
    }

    /// The first child `{ns}local`.
    pub fn child_in(&self, ns: &str, local: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.is(ns, local))
    }

    /// Every descendant, depth first in document order, this element excluded.
    pub fn descendants(&self) -> Vec<&Element> {
        let mut out = Vec::new();
        let mut stack: Vec<&Element> = self.children.iter().rev().collect();
        while let Some(e) = stack.pop() {
            out.push(e);
            stack.extend(e.children.iter().rev());
        }
        out
    }
}

/// Reads `xml` and returns its root element. Errors read "line N: malformed XML: …" (or
/// "line 1: no root element: …").
pub fn read(xml: &str) -> Result<Element, String> {
    let lines = Lines::of(xml);
    // a DOCTYPE is allowed (and its internal entities used), as every XML reader does
    let options = ParsingOptions {
        allow_dtd: true,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(xml, options).map_err(|e| malformed(xml, &lines, &e))?;
    Ok(element(xml, &lines, doc.root_element()))
}

/// Reads `xml` and hands a [`View`] of its root element to `reader`; fails as [`read`] does.
///
/// Most files are read into the [`compact`] tree; one it does not read (outside its subset
/// of XML, or maybe not well-formed) is read by roxmltree, which then accepts it, or
/// rejects it with the same message as [`read`]. Either way `reader` sees the same view.
pub fn read_view<R>(xml: &str, reader: impl FnOnce(View<'_>) -> R) -> Result<R, String> {
    let lines = Lines::of(xml);
    // every document this crate's tests read is also a test of the compact tree
    #[cfg(test)]
    differential::check(xml);
    if let Some(tree) = Tree::read(xml) {
        return Ok(reader(View {
            xml,
            lines: &lines,
            node: Node::Compact(&tree, tree.root()),
        }));
    }
    read_view_dom(xml, &lines, reader)
}

/// [`read_view`] by roxmltree.
fn read_view_dom<R>(xml: &str, lines: &Lines, reader: impl FnOnce(View<'_>) -> R) -> Result<R, String> {
    let options = ParsingOptions {
        allow_dtd: true,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(xml, options).map_err(|e| malformed(xml, lines, &e))?;
    Ok(reader(View {
        xml,
        lines,
        node: Node::Dom(doc.root_element()),
    }))
}

/// One element of a document [`read_view`] lends: what an [`Element`] holds, read from the
/// document when asked.
#[derive(Clone, Copy)]
pub struct View<'a> {
    xml: &'a str,
    lines: &'a Lines,
    node: Node<'a>,
}

/// The element of a [`View`] in the tree that holds it.
#[derive(Clone, Copy)]
enum Node<'a> {
    /// roxmltree's DOM: the files the compact tree does not read, and [`read`].
    Dom(roxmltree::Node<'a, 'a>),
    Compact(&'a Tree<'a>, compact::Id),
}

/// One attribute of a [`View`], its value unescaped and normalised.
#[derive(Clone, Copy, Debug)]
pub struct AttrView<'a> {
    /// Name as written, with its prefix.
    pub qname: &'a str,
    /// Local name.
    pub name: &'a str,
    /// Namespace URI (`None`: an unqualified attribute).
    pub ns: Option<&'a str>,
    pub value: &'a str,
    /// 1-based line of its name.
    pub line: usize,
}

impl<'a> View<'a> {
    fn of(&self, node: Node<'a>) -> View<'a> {
        View { node, ..*self }
    }

    /// Offset of its `<`.
    fn start(&self) -> usize {
        match self.node {
            Node::Dom(n) => n.range().start,
            Node::Compact(t, id) => t.start(id),
        }
    }

    /// Name as written, with its prefix (what messages show).
    pub fn qname(&self) -> &'a str {
        if let Node::Compact(t, id) = self.node {
            return t.qname(id);
        }
        let rest = &self.xml[self.start() + 1..];
        let end = rest
            .find(|c: char| c.is_whitespace() || c == '/' || c == '>')
            .unwrap_or(rest.len());
        &rest[..end]
    }

    /// Whether `self` and `other` are the same element of the document.
    pub fn same_as(&self, other: View<'_>) -> bool {
        match (self.node, other.node) {
            (Node::Dom(a), Node::Dom(b)) => a.range() == b.range(),
            (Node::Compact(a, i), Node::Compact(b, j)) => std::ptr::eq(a, b) && i == j,
            _ => false,
        }
    }

    /// Local name.
    pub fn name(&self) -> &'a str {
        match self.node {
            Node::Dom(n) => n.tag_name().name(),
            Node::Compact(t, id) => t.name(id).0,
        }
    }

    /// Namespace URI (`None`: no namespace).
    pub fn ns(&self) -> Option<&'a str> {
        match self.node {
            Node::Dom(n) => n.tag_name().namespace(),
            Node::Compact(t, id) => t.name(id).1,
        }
    }

    /// 1-based line of its `<`.
    pub fn line(&self) -> usize {
        self.lines.at(self.start())
    }

    /// Its attributes in document order; namespace declarations are not among them.
    pub fn attrs(&self) -> impl Iterator<Item = AttrView<'a>> + 'a {
        Attrs {
            xml: self.xml,
            lines: self.lines,
            inner: match self.node {
                Node::Dom(n) => AttrsIn::Dom(n.attributes()),
                Node::Compact(t, id) => AttrsIn::Compact(t, t.attr_range(id)),
            },
        }
    }

    /// Value of the unqualified attribute `name`.
    pub fn attr(&self, name: &str) -> Option<&'a str> {
        match self.node {
            Node::Dom(n) => n
                .attributes()
                .find(|a| a.namespace().is_none() && a.name() == name)
                .map(|a| a.value()),
            Node::Compact(t, id) => t.attr_value(id, name),
        }
    }

    /// The child elements, in document order.
    pub fn children(&self) -> impl Iterator<Item = View<'a>> + 'a {
        Children {
            view: *self,
            inner: match self.node {
                Node::Dom(n) => ChildrenIn::Dom(n.children()),
                Node::Compact(t, id) => ChildrenIn::Compact(t, t.first_child(id)),
            },
        }
    }

    /// The children whose name as written is `qname`.
    pub fn children_named(&self, qname: &'a str) -> impl Iterator<Item = View<'a>> + 'a {
        self.children().filter(move |c| c.qname() == qname)
    }

    /// The first child whose name as written is `qname`.
    pub fn child(&self, qname: &str) -> Option<View<'a>> {
        self.children().find(|c| c.qname() == qname)
    }

    /// The text and CDATA directly inside it, concatenated, and the line of the first of it
    /// that is not white space.
    pub fn text(&self) -> (String, Option<usize>) {
        let node = match self.node {
            Node::Dom(n) => n,
            Node::Compact(t, id) => {
                let (text, at) = t.text(id);
                return (text, at.map(|at| self.lines.at(at)));
            }
        };
        let mut text = String::new();
        let mut line = None;
        for child in node.children() {
            if let Some(t) = child.text().filter(|_| child.is_text()) {
                text.push_str(t);
                if line.is_none() && !t.trim().is_empty() {
                    let range = child.range();
                    let blank = self.xml[range.clone()].len() - self.xml[range.clone()].trim_start().len();
                    line = Some(self.lines.at(range.start + blank));
                }
            }
        }
        (text, line)
    }
}

// The iterators of a view, one enum over the two trees rather than chained options of
// both: these run for every element and attribute of a file that may hold millions.

/// The attributes of a [`View`].
struct Attrs<'a> {
    xml: &'a str,
    lines: &'a Lines,
    inner: AttrsIn<'a>,
}

enum AttrsIn<'a> {
    Dom(roxmltree::Attributes<'a, 'a>),
    Compact(&'a Tree<'a>, std::ops::Range<u32>),
}

impl<'a> Iterator for Attrs<'a> {
    type Item = AttrView<'a>;

    fn next(&mut self) -> Option<AttrView<'a>> {
        Some(match &mut self.inner {
            AttrsIn::Dom(it) => {
                let a = it.next()?;
                AttrView {
                    qname: &self.xml[a.range_qname()],
                    name: a.name(),
                    ns: a.namespace(),
                    value: a.value(),
                    line: self.lines.at(a.range_qname().start),
                }
            }
            AttrsIn::Compact(t, range) => {
                let (qname, name, ns, value, at) = t.attr(range.next()?);
                AttrView {
                    qname,
                    name,
                    ns,
                    value,
                    line: self.lines.at(at),
                }
            }
        })
    }
}

/// The child elements of a [`View`].
struct Children<'a> {
    view: View<'a>,
    inner: ChildrenIn<'a>,
}

enum ChildrenIn<'a> {
    Dom(roxmltree::Children<'a, 'a>),
    Compact(&'a Tree<'a>, Option<compact::Id>),
}

impl<'a> Iterator for Children<'a> {
    type Item = View<'a>;

    fn next(&mut self) -> Option<View<'a>> {
        let node = match &mut self.inner {
            ChildrenIn::Dom(it) => Node::Dom(it.find(|c| c.is_element())?),
            ChildrenIn::Compact(t, next) => {
                let c = (*next)?;
                *next = t.next_sibling(c);
                Node::Compact(t, c)
            }
        };
        Some(self.view.of(node))
    }
}

/// 1-based lines of byte offsets.
struct Lines(Vec<usize>);

impl Lines {
    fn of(xml: &str) -> Lines {
        Lines(xml.match_indices('\n').map(|(i, _)| i).collect())
    }

    fn at(&self, offset: usize) -> usize {
        self.0.partition_point(|&nl| nl < offset) + 1
    }
}

fn element(xml: &str, lines: &Lines, node: roxmltree::Node<'_, '_>) -> Element {
    Element::from(View {
        xml,
        lines,
        node: Node::Dom(node),
    })
}

impl From<View<'_>> for Element {
    fn from(v: View<'_>) -> Element {
        let (text, text_line) = v.text();
        Element {
            qname: v.qname().to_owned(),
            name: v.name().to_owned(),
            ns: v.ns().map(str::to_owned),
            line: v.line(),
            attrs: v
                .attrs()
                .map(|a| Attr {
                    qname: a.qname.to_owned(),
                    name: a.name.to_owned(),
                    ns: a.ns.map(str::to_owned),
                    value: a.value.to_owned(),
                    line: a.line,
                })
                .collect(),
            children: v.children().map(Element::from).collect(),
            text,
            text_line,
        }
    }
}

/// The message of a reading error, with the line where it was found.
fn malformed(xml: &str, lines: &Lines, e: &roxmltree::Error) -> String {
    use roxmltree::Error;
    match e {
        Error::NoRootNode => "line 1: no root element: the file holds no XML element".to_string(),
        // the reader tells no position for these: they are found where the file ends
        Error::UnclosedRootNode | Error::UnexpectedEndOfStream => format!(
            "line {}: malformed XML: {e}; the file ends before its elements are closed",
            lines.0.len() + 1
        ),
        Error::UnknownToken(pos) => match second_root(xml, lines, pos.row, pos.col) {
            Some(name) => format!(
                "line {}: malformed XML: a second root element <{name}> after the first one ended; an \
                 XML file has one root element: remove it or move it inside the root",
                pos.row
            ),
            None => format!("line {}: malformed XML: {e}", pos.row),
        },
        _ => format!("line {}: malformed XML: {e}", e.pos().row),
    }
}

/// The name of the element that starts at `row`:`col` (1-based, columns in characters), if
/// one does: after the root element has ended, that is a second root.
fn second_root(xml: &str, lines: &Lines, row: u32, col: u32) -> Option<String> {
    let line_start = match row {
        0 | 1 => 0,
        r => lines.0.get(r as usize - 2)? + 1,
    };
    let rest = xml[line_start..].chars().skip(col.saturating_sub(1) as usize);
    let mut rest = rest.peekable();
    if rest.next() != Some('<') || !rest.peek().is_some_and(|c| c.is_alphabetic() || *c == '_') {
        return None;
    }
    Some(
        rest.take_while(|c| !c.is_whitespace() && *c != '/' && *c != '>')
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::read;

    #[test]
    fn elements_attributes_and_text_know_their_lines_and_namespaces() {
        let xml = "<?xml version=\"1.0\"?>\n<s:Root xmlns:s=\"urn:s\"\n  a=\"1\"\n  s:b=\"x&amp;y\">\n  \
                   <s:Child/>\n  <Plain>\n\n    text</Plain>\n<!-- a comment -->\n</s:Root>\n";
        let root = read(xml).unwrap();
        assert_eq!(
            (root.qname.as_str(), root.name.as_str(), root.line),
            ("s:Root", "Root", 2)
        );
        assert!(root.is("urn:s", "Root"));
        assert_eq!(root.attr("a"), Some("1"));
        assert_eq!(
            root.attr("b"),
            None,
            "a qualified attribute is not an unqualified one"
        );
        let b = &root.attrs[1];
        assert_eq!(
            (b.qname.as_str(), b.ns.as_deref(), b.value.as_str(), b.line),
            ("s:b", Some("urn:s"), "x&y", 4)
        );
        assert_eq!(root.child_in("urn:s", "Child").map(|c| c.line), Some(5));
        let plain = root.child("Plain").unwrap();
        assert_eq!(
            (plain.line, plain.text_line, plain.text.trim()),
            (6, Some(8), "text")
        );
        assert_eq!(root.text_line, None, "white space and comments are not text");
    }

    #[test]
    fn malformed_xml_is_reported_at_the_line_where_it_is_found() {
        let e = read("<a>\n<b>\n</a>\n").unwrap_err();
        assert!(e.starts_with("line 3: malformed XML:"), "{e}");
        let e = read("<a>\n<b/>\n").unwrap_err();
        assert!(
            e.starts_with("line 3: malformed XML:") && e.contains("the file ends"),
            "{e}"
        );
        let e = read("<a xmlns:p=\"urn:p\"/>\n<p:a/>").unwrap_err();
        assert!(
            e.starts_with("line 2:") && e.contains("second root element <p:a>"),
            "{e}"
        );
        let e = read("<a>\n<q:b/></a>").unwrap_err();
        assert!(e.starts_with("line 2:") && e.contains("'q'"), "{e}");
    }
}
