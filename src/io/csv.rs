//! CSV field quoting shared by the table writers and record splitting for the table
//! readers (RFC 4180, one record per line).

/// Quotes a CSV field when it holds a separator, quote or line break (RFC 4180).
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// The records after the header line of `text`: each non-blank line's 1-based number and
/// its fields, or an error naming `path` and the line.
pub fn data_records<'a>(
    path: &'a std::path::Path,
    text: &'a str,
) -> impl Iterator<Item = Result<(usize, Vec<String>), super::FormatError>> + 'a {
    text.lines()
        .enumerate()
        .skip(1)
        .filter(|(_, line)| !line.trim().is_empty())
        .map(move |(index, line)| {
            let number = index + 1;
            split_csv_line(line)
                .map(|fields| (number, fields))
                .map_err(|e| super::FormatError::line(path, number, e))
        })
}

/// The fields of one CSV line (RFC 4180 quoting; a quoted field may hold commas and
/// doubled quotes, not line breaks). `Err` says what is wrong with the quoting.
pub fn split_csv_line(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut chars = line.trim_end_matches(['\r', '\n']).chars().peekable();
    loop {
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => return Err("a quoted field is not closed".into()),
                }
            }
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(',') => fields.push(std::mem::take(&mut field)),
                Some(c) => return Err(format!("`{c}` after a closing quote")),
            }
            continue;
        }
        match chars.next() {
            None => {
                fields.push(field);
                return Ok(fields);
            }
            Some(',') => fields.push(std::mem::take(&mut field)),
            Some(c) => field.push(c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_split_into_the_fields_the_writer_quoted() {
        let fields = ["lichen", "a,b", "say \"hi\"", "", "x"];
        let line: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
        assert_eq!(split_csv_line(&line.join(",")).unwrap(), fields);
        assert_eq!(split_csv_line("1,,3\r\n").unwrap(), ["1", "", "3"]);
        assert_eq!(split_csv_line("").unwrap(), [""]);
        assert!(split_csv_line("\"open,1").is_err());
        assert!(split_csv_line("\"a\"b,1").is_err());
    }

    #[test]
    fn fields_are_quoted_only_when_needed() {
        assert_eq!(csv_field("lichen"), "lichen");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field("two\nlines"), "\"two\nlines\"");
    }
}
