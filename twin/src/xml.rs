//! Minimal XML re-serialisation used to merge MJCF fragments (with attribute rewriting).

use roxmltree::Node;

/// Escape text for an attribute value or text node.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(ch),
        }
    }
    out
}

/// Serialise `node` and its subtree. `rewrite(node, attr, value)` may return a replacement value.
pub fn serialize(
    node: Node<'_, '_>,
    rewrite: &dyn Fn(Node<'_, '_>, &str, &str) -> Option<String>,
    indent: usize,
    out: &mut String,
) {
    if node.is_text() {
        let t = node.text().unwrap_or("").trim();
        if !t.is_empty() {
            out.push_str(&escape(t));
        }
        return;
    }
    if !node.is_element() {
        return;
    }
    let pad = "  ".repeat(indent);
    out.push_str(&pad);
    out.push('<');
    out.push_str(node.tag_name().name());
    for a in node.attributes() {
        let v = rewrite(node, a.name(), a.value()).unwrap_or_else(|| a.value().to_string());
        out.push(' ');
        out.push_str(a.name());
        out.push_str("=\"");
        out.push_str(&escape(&v));
        out.push('"');
    }
    let children: Vec<_> = node
        .children()
        .filter(|c| c.is_element() || (c.is_text() && !c.text().unwrap_or("").trim().is_empty()))
        .collect();
    if children.is_empty() {
        out.push_str("/>\n");
        return;
    }
    out.push_str(">\n");
    for c in children {
        serialize(c, rewrite, indent + 1, out);
    }
    out.push_str(&pad);
    out.push_str("</");
    out.push_str(node.tag_name().name());
    out.push_str(">\n");
}

/// Serialise the children of every top-level `<tag>` section of an MJCF root.
pub fn section_children(
    root: Node<'_, '_>,
    tag: &str,
    rewrite: &dyn Fn(Node<'_, '_>, &str, &str) -> Option<String>,
) -> String {
    let mut out = String::new();
    for sec in root.children().filter(|n| n.has_tag_name(tag)) {
        for c in sec.children() {
            serialize(c, rewrite, 2, &mut out);
        }
    }
    out
}
