//! A nesting limit checked on YAML text before it is parsed. The parser's time grows with the
//! square of the flow-collection depth (`[[[[...` or `{a: {a: ...`: 100,000 levels in 200 kB
//! take minutes), and no scenario or sweep file nests deeper than a handful of levels, so text
//! nesting deeper than [`MAX_YAML_DEPTH`] is refused in one linear pass, naming the line.
//!
//! The scan counts flow brackets (`[`, `{`) outside quoted scalars and comments, plus the
//! block collections opened on one line by compact `- ` entries (`- - - x`), each with the
//! indentation depth of its line. It over-estimates rather than under-estimates: a bracket
//! inside a plain scalar counts too (no valid scenario has one).

/// The deepest nesting accepted in a scenario or sweep file (flow and block collections
/// together; the deepest bundled file nests 4 levels).
pub const MAX_YAML_DEPTH: usize = 64;

/// Text nesting deeper than [`MAX_YAML_DEPTH`]: where it first got too deep.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("nesting deeper than {MAX_YAML_DEPTH} levels (a scenario file nests only a few)")]
pub struct TooDeep {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
}

/// Checks that `src` nests at most [`MAX_YAML_DEPTH`] levels.
///
/// # Errors
/// The first place deeper than the limit.
pub fn check(src: &str) -> Result<(), TooDeep> {
    let mut flow = 0usize;
    // block levels: the indentations of the open block collections
    let mut blocks: Vec<usize> = Vec::new();
    for (l, line) in src.lines().enumerate() {
        let too_deep = |col: usize| TooDeep {
            line: l + 1,
            column: col + 1,
        };
        let bytes = line.as_bytes();
        let mut i = 0;
        if flow == 0 {
            let indent = bytes.iter().take_while(|&&b| b == b' ').count();
            let content = &bytes[indent..];
            if !content.is_empty() && content[0] != b'#' {
                while blocks.last().is_some_and(|&b| b >= indent) {
                    blocks.pop();
                }
                blocks.push(indent);
                // compact nested entries on one line: `- - - x`, `? ? x`
                let mut j = indent;
                while j + 1 < bytes.len() && matches!(bytes[j], b'-' | b'?') && bytes[j + 1] == b' ' {
                    j += 2;
                    while j < bytes.len() && bytes[j] == b' ' {
                        j += 1;
                    }
                    blocks.push(j);
                }
                if blocks.len() > MAX_YAML_DEPTH {
                    return Err(too_deep(indent));
                }
            }
        }
        // the previous byte, for "is a quote at the start of a token"
        let mut prev = b' ';
        while i < bytes.len() {
            let b = bytes[i];
            match b {
                b'#' if prev == b' ' || prev == b'\t' => break,
                b'"' | b'\'' if matches!(prev, b' ' | b'\t' | b'[' | b'{' | b',' | b':' | b'-' | b'?') => {
                    // skip the quoted scalar (on this line; a multi-line one is rare and is
                    // only scanned less strictly)
                    i += 1;
                    while i < bytes.len() {
                        if b == b'"' && bytes[i] == b'\\' {
                            i += 2;
                            continue;
                        }
                        if bytes[i] == b {
                            if b == b'\'' && bytes.get(i + 1) == Some(&b'\'') {
                                i += 2;
                                continue;
                            }
                            break;
                        }
                        i += 1;
                    }
                }
                b'[' | b'{' => {
                    flow += 1;
                    if flow + blocks.len() > MAX_YAML_DEPTH {
                        return Err(too_deep(i));
                    }
                }
                b']' | b'}' => flow = flow.saturating_sub(1),
                _ => {}
            }
            prev = b;
            i += 1;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordinary_files_pass() {
        for (name, yaml) in crate::bundled::BUNDLED {
            check(yaml).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        check("a: '[[[[['\nb: \"{{{{\\\"{{\" # [[[[\nc: it's [x]\n").unwrap();
    }

    #[test]
    fn deep_nesting_is_refused_with_its_place() {
        let flow = format!(
            "vehicle: {}{}",
            "[".repeat(MAX_YAML_DEPTH + 1),
            "]".repeat(MAX_YAML_DEPTH + 1)
        );
        assert_eq!(check(&flow).unwrap_err().line, 1);
        let ok = format!(
            "a: {}{}",
            "[".repeat(MAX_YAML_DEPTH - 1),
            "]".repeat(MAX_YAML_DEPTH - 1)
        );
        check(&ok).unwrap();
        let compact = format!("a:\n  {}x\n", "- ".repeat(MAX_YAML_DEPTH + 1));
        assert_eq!(check(&compact).unwrap_err().line, 2);
        let mut block = String::new();
        for d in 0..=MAX_YAML_DEPTH {
            block += &format!("{}k:\n", " ".repeat(d));
        }
        assert!(check(&block).is_err());
    }
}
