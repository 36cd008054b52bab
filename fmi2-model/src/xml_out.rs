//! Writing XML for both FMI versions' modelDescription.xml (this crate's `write` and
//! `fmi3-model`'s): elements indented by two spaces through quick-xml, attributes in the
//! order they are pushed, optional ones only when set. The writers say what is written; this
//! says how an element and an attribute are spelt, once.

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use crate::xs::format_xs_double;

/// Attributes of one element, in the order they are written.
pub type Attrs<'a> = Vec<(&'a str, String)>;

/// An XML document being written: the declaration first, then the elements.
pub struct XmlWriter(Writer<Vec<u8>>);

impl Default for XmlWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl XmlWriter {
    /// A document that starts with `<?xml version="1.0" encoding="UTF-8"?>`.
    pub fn new() -> Self {
        let mut w = XmlWriter(Writer::new_with_indent(Vec::new(), b' ', 2));
        w.event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
        w
    }

    fn event(&mut self, ev: Event<'_>) {
        self.0.write_event(ev).expect("writing to a Vec cannot fail");
    }

    fn element(&mut self, name: &str, attrs: &[(&str, String)], empty: bool) {
        let mut e = BytesStart::new(name);
        for (k, v) in attrs {
            e.push_attribute((*k, v.as_str()));
        }
        self.event(if empty { Event::Empty(e) } else { Event::Start(e) });
    }

    /// `<name attrs…>`, closed later by [`Self::close`].
    pub fn open(&mut self, name: &str, attrs: &[(&str, String)]) {
        self.element(name, attrs, false);
    }

    /// `<name attrs…/>`.
    pub fn empty(&mut self, name: &str, attrs: &[(&str, String)]) {
        self.element(name, attrs, true);
    }

    /// `</name>`.
    pub fn close(&mut self, name: &str) {
        self.event(Event::End(BytesEnd::new(name)));
    }

    /// The document, ending with a newline.
    pub fn finish(self) -> String {
        let mut out = String::from_utf8(self.0.into_inner()).expect("quick-xml writes UTF-8");
        out.push('\n');
        out
    }
}

/// Pushes `name = value` when there is a value.
pub fn push<'a>(attrs: &mut Attrs<'a>, name: &'a str, value: Option<String>) {
    if let Some(v) = value {
        attrs.push((name, v));
    }
}

/// An xs:boolean as written: `true` or `false`.
pub fn boolean(b: bool) -> String {
    if b { "true" } else { "false" }.to_owned()
}

/// [`push`] of an xs:boolean.
pub fn push_bool<'a>(attrs: &mut Attrs<'a>, name: &'a str, value: Option<bool>) {
    push(attrs, name, value.map(boolean));
}

/// [`push`] of an xs:double, in its shortest round-trip spelling.
pub fn push_double<'a>(attrs: &mut Attrs<'a>, name: &'a str, value: Option<f64>) {
    push(attrs, name, value.map(format_xs_double));
}

/// [`push`] of anything written as its `Display`.
pub fn push_display<'a, T: ToString>(attrs: &mut Attrs<'a>, name: &'a str, value: Option<T>) {
    push(attrs, name, value.map(|v| v.to_string()));
}
