//! The pieces of a VTK XML file that every writer needs, shared by this crate's `.vtu` writer and
//! by other crates' writers (mefi-fluid's `.vti`): an inline binary `DataArray` and the escaping
//! of attribute values.
//!
//! The encoding is the VTK file-format specification's ("VTK XML Formats", VTK User's Guide,
//! Kitware) `format="binary"` for a file whose `VTKFile` element declares
//! `header_type="UInt64"` and no compressor: the base64 encoding of
//! `[u64 byte count][raw little-endian values]`, one base64 block per array.

use std::fmt::Write as _;

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;

/// Appends one inline binary `<DataArray>` element (on its own line, indented for a
/// `Piece`'s `PointData`/`CellData`/`Points`/`Cells`) to `s`: VTK type `ty` (`"Float64"`,
/// `"Int32"`, `"UInt8"`, …), the optional `Name` (escaped), `NumberOfComponents` when not 1, and
/// the base64 of the `u64` little-endian byte count of `data` followed by `data`, which must
/// already hold the values little-endian.
pub fn push_data_array(
    s: &mut String,
    ty: &str,
    name: Option<&str>,
    components: usize,
    data: &[u8],
) {
    let mut raw = Vec::with_capacity(8 + data.len());
    raw.extend_from_slice(&(data.len() as u64).to_le_bytes());
    raw.extend_from_slice(data);
    let _ = write!(s, "        <DataArray type=\"{ty}\"");
    if let Some(name) = name {
        let _ = write!(s, " Name=\"{}\"", xml_escape(name));
    }
    if components != 1 {
        let _ = write!(s, " NumberOfComponents=\"{components}\"");
    }
    s.push_str(" format=\"binary\">");
    BASE64.encode_string(&raw, s);
    s.push_str("</DataArray>\n");
}

/// `text` with the five XML special characters (`& < > " '`) replaced by their entities, for use
/// inside a double-quoted attribute (XML 1.0, §2.4).
pub fn xml_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_array_is_base64_of_u64_length_then_data() {
        let mut s = String::new();
        push_data_array(&mut s, "UInt8", Some("a<b"), 1, &[1, 2, 3]);
        let body = s.split('>').nth(1).unwrap().split('<').next().unwrap();
        let raw = BASE64.decode(body).unwrap();
        assert_eq!(raw, [3, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3]);
        assert!(s.contains("Name=\"a&lt;b\""));
        assert!(!s.contains("NumberOfComponents"));
        let mut v = String::new();
        push_data_array(&mut v, "Float32", None, 3, &[0; 12]);
        assert!(v.starts_with("        <DataArray type=\"Float32\" NumberOfComponents=\"3\" "));
        assert!(!v.contains("Name="));
    }

    #[test]
    fn the_five_special_characters_are_escaped() {
        assert_eq!(
            xml_escape("a&b<c>d\"e'f ω"),
            "a&amp;b&lt;c&gt;d&quot;e&apos;f ω"
        );
    }
}
