//! [`xml_enum!`](crate::xml_enum): an enumeration whose variants are spelt as attribute
//! values or element names in modelDescription.xml, declared once for both FMI versions
//! (this crate's types and `fmi3-model`'s).

/// Declares an enumeration with the XML name of each variant: `ALL` and `XML_NAMES` (in
/// declaration order), `xml_name`/`name`, `from_xml` (exact: the schemas' enumerations are
/// case-sensitive and not trimmed) and `Display` as the XML name.
///
/// A variant may carry an explicit discriminant (`Real = 0 => "Real"`): FMI 2.0's do,
/// because the exporter hashes them into its GUID (`fmi2_slave::VarTable::guid`), so that
/// renumbering a variant would change every GUID. Further derives (`Default` with a
/// `#[default]` variant) go in the attributes before the name.
#[macro_export]
macro_rules! xml_enum {
    ($(#[$meta:meta])* $name:ident { $($(#[$vmeta:meta])* $variant:ident $(= $n:literal)? => $xml:literal,)* }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vmeta])* $variant $(= $n)?,)*
        }

        // Not every enumeration needs every item.
        #[allow(dead_code)]
        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),*];

            /// The XML names, in the order of [`Self::ALL`] (the schema's enumeration).
            pub const XML_NAMES: &'static [&'static str] = &[$($xml),*];

            /// The name in modelDescription.xml.
            pub const fn xml_name(self) -> &'static str {
                match self {
                    $($name::$variant => $xml,)*
                }
            }

            /// The same as [`Self::xml_name`]; the importer's spelling.
            pub const fn name(self) -> &'static str {
                self.xml_name()
            }

            /// The variant written `s` in modelDescription.xml.
            pub fn from_xml(s: &str) -> Option<Self> {
                match s {
                    $($xml => Some($name::$variant),)*
                    _ => None,
                }
            }
        }

        impl ::core::fmt::Display for $name {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str(self.xml_name())
            }
        }
    };
}
