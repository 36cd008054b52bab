//! The compact tree against roxmltree: for every document of a corpus (the samples of this
//! crate and of fmi3-model, hand-written tricky ones, and systematic one-character
//! mutations of real descriptions), the compact reader either declines it or shows exactly
//! what roxmltree shows, and roxmltree accepts it. [`check`] also runs on every document
//! `read_view` reads in this crate's tests.

use std::fmt::Write;

use super::compact::Tree;
use super::{read_view, read_view_dom, Lines, Node, View};

/// Everything a reader can ask of `v` and its descendants, as text.
fn dump(v: View<'_>, root: View<'_>, out: &mut String) {
    let _ = writeln!(
        out,
        "<{} name={} ns={:?} line={} root={}",
        v.qname(),
        v.name(),
        v.ns(),
        v.line(),
        v.same_as(root)
    );
    for a in v.attrs() {
        let _ = writeln!(
            out,
            "  @{} name={} ns={:?} value={:?} line={} attr()={:?}",
            a.qname,
            a.name,
            a.ns,
            a.value,
            a.line,
            v.attr(a.name)
        );
    }
    // lookups of names that may be absent, prefixed, or the local part of a prefixed one
    let looked: Vec<_> = [
        "name",
        "b",
        "x",
        "p:x",
        "xsi:noNamespaceSchemaLocation",
        "noNamespaceSchemaLocation",
    ]
    .map(|n| v.attr(n))
    .into();
    let _ = writeln!(out, "  lookups={looked:?}");
    let (text, line) = v.text();
    let _ = writeln!(out, "  text={text:?} line={line:?}");
    if let Some(first) = v.children().next() {
        let named = v.children_named(first.qname()).count();
        let child = v.child(first.qname()).map(|c| c.same_as(first));
        let _ = writeln!(out, "  named={named} child={child:?}");
    }
    for c in v.children() {
        dump(c, root, out);
    }
    let _ = writeln!(out, ">");
}

/// The dump of the compact view of `xml`, if the compact tree reads it.
fn compact(xml: &str, lines: &Lines) -> Option<String> {
    let tree = Tree::read(xml)?;
    let root = View {
        xml,
        lines,
        node: Node::Compact(&tree, tree.root()),
    };
    let mut out = String::new();
    dump(root, root, &mut out);
    Some(out)
}

/// Whether the compact tree read `xml`; panics if it shows something else than roxmltree.
pub(super) fn check(xml: &str) -> bool {
    let lines = Lines::of(xml);
    let Some(fast) = compact(xml, &lines) else {
        return false;
    };
    let dom = read_view_dom(xml, &lines, |root| {
        let mut out = String::new();
        dump(root, root, &mut out);
        out
    });
    match dom {
        Ok(dom) => assert!(
            dom == fast,
            "the views differ for {xml:?}:\n{dom}\n--- compact:\n{fast}"
        ),
        Err(e) => panic!("the compact tree accepts what roxmltree rejects ({e}): {xml:?}"),
    }
    true
}

const VALID: &str = include_str!("../tests/valid.xml");

/// The samples of this crate, of fmi3-model and of the orchestrator's test FMUs.
const SAMPLES: &[&str] = &[
    VALID,
    include_str!("../../../fmi3-model/tests/data/BouncingBall.xml"),
    include_str!("../../../fmi3-model/tests/data/Arrays.xml"),
    include_str!("../../../orchestrator/tests/fixtures/c-fmu/modelDescription.xml"),
    include_str!("../../../orchestrator/tests/fixtures/fmi3-c/modelDescription.xml"),
    include_str!("../../../orchestrator/tests/fixtures/fmi3/modelDescription.xml"),
    include_str!("../../../orchestrator/tests/fixtures/me-only/modelDescription.xml"),
    include_str!("../../../fmi3-model/tests/data/minimal.xml"),
];

/// Documents the compact tree must read (so that the comparison says something about
/// what they hold).
const TRICKY_READ: &[&str] = &[
    "<a/>",
    "<a></a>",
    "<a>\n</a>",
    "\u{feff}<?xml version=\"1.0\"?><a/>",
    "<?xml version='1.0' encoding='utf-8' standalone='yes' ?>\n<a/>\n",
    "<!-- before -->\n<a/>\n<!-- after -->\n",
    "<a b=\"x &amp; &lt;y&gt; &quot;q&quot; &apos;\" c='\"' d=\"'\"/>",
    "<a b=\"1&#10;2&#9;3&#13;4&#x41;&#x1F600;\"/>",
    "<a b=\"tab\there\nnewline\r\ncrlf\rcr  two\"/>",
    "<a b=\"&#13;\r\n&#10;\n\r\r\"/>",
    "<a\n  b = \"1\"\n\tc\n=\n'2'\r\n/>",
    "<a>x &amp; y &#60;z&#62; &#x20AC;</a>",
    "<a>line\r\nline\rline\r</a>",
    "<a>&#13;\r\nx&#65;\r\n\r&#65;\r</a>",
    "<a>\r\n  <b/>\r\n  text\r\n</a>",
    "<a>  <![CDATA[ <x> & ]] ]]>  tail</a>",
    "<a><![CDATA[\r\n\nx\r]]>y<![CDATA[]]></a>",
    "<a>\n  <!-- c -->\n  t1 <!-- d --> t2\n  <b/>t3</a>",
    "<a>\n\n   <!---->   \n  real</a>",
    "<a>\u{a0}\u{2003}<b>\u{a0}x</b></a>",
    "<a>\n  <b>  \n  </b>\n  <c> <d/> </c>\n</a>",
    "<a xmlns:p=\"urn:p\" xmlns:q=\"urn:q\" p:x=\"1\" q:x=\"2\" x=\"3\"><p:b q:y=\"\"/><q:c/></a>",
    "<p:a xmlns:p=\"urn:p\" p:b=\"1\"/>",
    "<a p:b=\"1\" xmlns:p=\"urn:p\"/>",
    "<a>\n\t<b c=\"1\"\n\t   d=\"2\">\n\t\ttext &amp; more\n\t</b>\n</a>\n\n",
    "<a>]</a>",
    "<a>]]</a>",
    "<a>></a>",
    "<_a-b.c d.e-f_=\"\"/>",
    "<a>caf\u{e9} \u{1F600}</a>",
    "<a></a >",
    "<a></a\n>",
    "<a>&#x10FFFF;</a>",
];

/// Documents to compare whoever reads them (mostly the fallback, or an error).
const TRICKY_ANY: &[&str] = &[
    "",
    "   ",
    "<!-- only a comment -->",
    "text",
    "<a/>text",
    "text<a/>",
    "<a/><b/>",
    "<a/>\n<b/>",
    "<a>",
    "<a><b></a>",
    "<a></b>",
    "<a><b></b>",
    "</a>",
    "<a b=\"<\"/>",
    "<a b=\"&\"/>",
    "<a b=\"&amp\"/>",
    "<a b=\"&foo;\"/>",
    "<a b=\"&#0;\"/>",
    "<a b=\"&#1;\"/>",
    "<a b=\"&#xD800;\"/>",
    "<a b=\"&#X41;\"/>",
    "<a b=\"&#x;\"/>",
    "<a b=\"&#;\"/>",
    "<a b=\"&#99999999999;\"/>",
    "<a b=\"&#x110000;\"/>",
    "<a>&</a>",
    "<a>&#0;</a>",
    "<a>&unknown;</a>",
    "<a>a]]>b</a>",
    "<a b=\"1\" b=\"2\"/>",
    "<a b=\"1\"b=\"2\"/>",
    "<a b=1/>",
    "<a b/>",
    "<a =\"1\"/>",
    "<1a/>",
    "<a 1b=\"\"/>",
    "<-a/>",
    "<a.b/>",
    "<a:b/>",
    "<a xmlns:a=\"u\"><a:b/></a:a>",
    "<a xmlns=\"urn:d\"><b/></a>",
    "<a xmlns:p=\"\"/>",
    "<a xmlns:xml=\"http://www.w3.org/XML/1998/namespace\"/>",
    "<a xmlns:p=\"http://www.w3.org/XML/1998/namespace\"/>",
    "<a xmlns:p=\"u\" xmlns:p=\"u\"/>",
    "<a xmlns:p=\"u\" xmlns:q=\"u\" p:x=\"1\" q:x=\"2\"/>",
    "<a xml:lang=\"en\"/>",
    "<a><b xmlns:p=\"u\"/></a>",
    "<p:a/>",
    "<a p:b=\"1\"/>",
    "<a:b:c xmlns:a=\"u\"/>",
    "<a xmlns:p=\"u&amp;v\" p:b=\"\"/>",
    "<a xmlns:p=\"u\tv\" p:b=\"\"/>",
    "<é/>",
    "<a é=\"\"/>",
    "<a>\u{1}</a>",
    "<a b=\"\u{1}\"/>",
    "<a>\u{fffe}</a>",
    "<a>\u{ffff}</a>",
    "<a><!-- a -- b --></a>",
    "<a><!-- a ---></a>",
    "<a><!-- a -->",
    "<a><![CDATA[x]]></a><![CDATA[y]]>",
    "<a><![CDATA[x]></a>",
    "<a><?pi data?></a>",
    "<?pi data?><a/>",
    "<?xml version=\"1.0\"?><?xml version=\"1.0\"?><a/>",
    " <?xml version=\"1.0\"?><a/>",
    "<?xml version=\"1.0\" ?><a/>",
    "<?xml version=\"1.0\"encoding=\"UTF-8\"?><a/>",
    "<?xml encoding=\"UTF-8\"?><a/>",
    "<?xml version=\"1.0\" standalone=\"yes\" encoding=\"UTF-8\"?><a/>",
    "<?xml version=\"1.0\"?>",
    "<?xml?><a/>",
    "<?xml  version=\"1.0\"?><a/>",
    "<?xml\tversion=\"1.0\"?><a/>",
    "<?XML version=\"1.0\"?><a/>",
    "<!DOCTYPE a><a/>",
    "<!DOCTYPE a [<!ENTITY e \"ent\">]><a b=\"&e;\">&e;</a>",
    "<!DOCTYPE a [<!ENTITY e \"<b/>\">]><a>&e;</a>",
    "<a/\n>",
    "<a / >",
    "<a b=\"1\"/ >",
    "<a>< b/></a>",
    "<a></ a>",
    "<a b=\"1\" / >",
    "<a b='1\"/>",
    "<a b=\"1'/>",
    "\u{feff}\u{feff}<a/>",
    "<a/>\u{feff}",
    "<a>\r</a>\r",
    "<a/>\u{a0}",
];

/// `xml` with the character at each position deleted, doubled, or replaced by each of a
/// set of characters that matter to XML, one edit per document.
fn mutations(xml: &str) -> Vec<String> {
    const SWAPS: &[char] = &[
        '<', '>', '&', '"', '\'', '=', '/', ' ', '\n', '\r', '\t', ':', '-', '!', '?', ']', ';', '#', 'a',
        '1', 'x', '\u{1}', '\u{e9}',
    ];
    let mut out = Vec::new();
    for (i, c) in xml.char_indices() {
        let (head, tail) = (&xml[..i], &xml[i + c.len_utf8()..]);
        out.push(format!("{head}{tail}"));
        out.push(format!("{head}{c}{c}{tail}"));
        for &s in SWAPS.iter().filter(|&&s| s != c) {
            out.push(format!("{head}{s}{tail}"));
        }
    }
    out
}

#[test]
fn the_compact_tree_shows_what_roxmltree_shows_or_leaves_the_document_to_it() {
    for xml in SAMPLES.iter().chain(TRICKY_READ) {
        assert!(check(xml), "the compact tree should read {xml:?}");
    }
    for xml in TRICKY_ANY {
        check(xml);
    }
    // a small description that uses the tricky parts, and two real ones
    let tricky = "\u{feff}<?xml version=\"1.0\" encoding=\"UTF-8\"?>\r\n<!-- c -->\r\n<fmiModelDescription \
                  xmlns:xsi=\"urn:x\" xsi:a=\"&amp;&#10;\t\" b='1'>\r\n  <E a=\"&lt;x\r\ny\"/>\r\n  \
                  <T> t &#65;<![CDATA[c\r\n]]><!-- d -->u </T>\r\n</fmiModelDescription>\r\n";
    assert!(check(tricky));
    let (mut read, mut total) = (0, 0);
    for base in [tricky, SAMPLES[7], VALID] {
        for xml in mutations(base) {
            total += 1;
            read += usize::from(check(&xml));
        }
    }
    // many single edits break the document (roxmltree rejects about two in three of
    // them); of those it accepts, the compact tree reads all but those that leave the
    // subset (a non-ASCII name, a namespace URI to normalise…)
    assert!(total > 100_000 && read > total / 4, "{read} of {total}");
}

#[test]
fn read_view_gives_the_same_result_either_way() {
    for xml in SAMPLES.iter().chain(TRICKY_READ).chain(TRICKY_ANY) {
        let dump = |root: View<'_>| {
            let mut out = String::new();
            dump(root, root, &mut out);
            out
        };
        let lines = Lines::of(xml);
        assert_eq!(read_view(xml, dump), read_view_dom(xml, &lines, dump), "{xml:?}");
    }
}
