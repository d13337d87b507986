//! What the self-contained HTML reports share: escaping, colours and the page style (no
//! scripts, no external styles or fonts).

/// `text` safe inside HTML and SVG text and attribute values.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An sRGB colour as `#rrggbb`.
pub fn hex(color: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", color[0], color[1], color[2])
}

/// The reports' style sheet.
pub const PAGE_STYLE: &str = "body{font-family:sans-serif;margin:2em;color:#222;max-width:1100px}\
table{border-collapse:collapse;margin:0.5em 0 1.5em}\
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}\
th{background:#eee}td.l,th.l{text-align:left}\
.sw{display:inline-block;width:0.9em;height:0.9em;border:1px solid #555;margin-right:0.4em;vertical-align:-0.1em}\
figure{display:inline-block;margin:0 1em 1em 0}figcaption{font-size:90%}\
svg{border:1px solid #ccc;background:#fafafa}";

/// The start of a report page, through its `<h1>` (`title` is escaped here).
pub fn page_start(title: &str) -> String {
    let title = escape(title);
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{title}</title>\n<style>{PAGE_STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_characters_are_escaped_and_colours_are_hex() {
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
        assert_eq!(hex([255, 0, 16]), "#ff0010");
        assert!(page_start("x < y").contains("<h1>x &lt; y</h1>"));
    }
}
