//! A bound on the element nesting of XML text, found without building a tree.
//!
//! `roxmltree` parses nested elements by recursion, so a file with tens of thousands of nested
//! elements overflows the stack and aborts the process. Files from users (MJCF objects, URDF) are
//! therefore measured with [`nesting_bound`] first and refused above a limit.

/// Upper bound on the element nesting depth a parser reaches reading `text` (the root element
/// counts 1). Exact for well-formed documents without a DTD; comments, CDATA sections,
/// processing instructions and quoted attribute values are skipped. Elements inside a
/// `<!DOCTYPE …>` (entity values, which a parser may expand up to 10 levels deep) count 10 each,
/// so the bound stays an upper bound. Linear in the length of `text`.
pub fn nesting_bound(text: &str) -> usize {
    let b = text.as_bytes();
    let n = b.len();
    let find = |from: usize, pat: &[u8]| -> usize {
        b.get(from..)
            .and_then(|rest| rest.windows(pat.len()).position(|w| w == pat))
            .map_or(n, |k| from + k + pat.len())
    };
    let is_name_start = |c: u8| c.is_ascii_alphabetic() || c == b'_' || c == b':' || c >= 0x80;
    let (mut i, mut depth, mut deepest, mut dtd_elements) = (0, 0usize, 0usize, 0usize);
    while i < n {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = find(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = find(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = find(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            // A declaration (DOCTYPE with an internal subset in brackets).
            let (mut j, mut brackets) = (i + 2, 0usize);
            while j < n {
                match b[j] {
                    b'[' => brackets += 1,
                    b']' => brackets = brackets.saturating_sub(1),
                    b'<' if b.get(j + 1).copied().is_some_and(is_name_start) => dtd_elements += 1,
                    b'>' if brackets == 0 => break,
                    _ => {}
                }
                j += 1;
            }
            i = j + 1;
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = find(i + 2, b">");
        } else {
            // A start tag (or stray '<', counted as one: the bound only grows).
            depth += 1;
            deepest = deepest.max(depth);
            let (mut j, mut quote) = (i + 1, None);
            while j < n {
                let c = b[j];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => break,
                    None => {}
                }
                j += 1;
            }
            if j < n && b[j - 1] == b'/' {
                depth -= 1;
            }
            i = j + 1;
        }
    }
    deepest.saturating_add(dtd_elements.saturating_mul(10))
}

#[cfg(test)]
mod tests {
    use super::nesting_bound;

    #[test]
    fn when_xml_is_measured_expect_the_nesting_of_its_elements() {
        assert_eq!(nesting_bound(""), 0);
        assert_eq!(nesting_bound("<a/>"), 1);
        assert_eq!(
            nesting_bound("<?xml version=\"1.0\"?>\n<a><b/><c><d x=\"/>\"/></c></a>"),
            3
        );
        assert_eq!(
            nesting_bound("<a><!-- <b><b><b> --><![CDATA[<c><c>]]><d a='>'>t</d></a>"),
            2
        );
        let deep = format!("{}{}", "<b>".repeat(5000), "</b>".repeat(5000));
        assert_eq!(nesting_bound(&deep), 5000);
        // Entity values may be expanded in place: counted 10 deep each.
        let dtd = "<!DOCTYPE a [<!ENTITY e \"<x><x/></x>\">]><a>&e;</a>";
        assert!(nesting_bound(dtd) >= 21, "{}", nesting_bound(dtd));
    }
}
