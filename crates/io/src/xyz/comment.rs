//! The comment line of extended XYZ: its `key=value` pairs (ASE's way) and the column
//! layout that `Properties=` gives.

/// Splits an extended XYZ comment line into `key=value` pairs, ASE's way: values may be
/// double-quoted (with `\"` and `\\` escapes) or bracketed (`{…}`, `[…]`); a key with no
/// `=` is a flag, given the value `T`. Never fails: an unclosed quote runs to the end.
pub fn parse_comment(comment: &str) -> Vec<(String, String)> {
    let chars: Vec<char> = comment.chars().collect();
    let mut i = 0;
    let mut pairs = Vec::new();
    let skip_ws = |i: &mut usize| {
        while *i < chars.len() && chars[*i].is_whitespace() {
            *i += 1;
        }
    };
    loop {
        skip_ws(&mut i);
        if i >= chars.len() {
            break;
        }
        let start = i;
        while i < chars.len() && !chars[i].is_whitespace() && chars[i] != '=' {
            i += 1;
        }
        let key: String = chars[start..i].iter().collect();
        let after_key = i;
        skip_ws(&mut i);
        if i < chars.len() && chars[i] == '=' {
            i += 1;
            skip_ws(&mut i);
            let mut value = String::new();
            match chars.get(i) {
                Some('"') => {
                    i += 1;
                    while i < chars.len() && chars[i] != '"' {
                        if chars[i] == '\\' && i + 1 < chars.len() {
                            i += 1;
                        }
                        value.push(chars[i]);
                        i += 1;
                    }
                    i += 1; // the closing quote (past the end if unclosed)
                }
                Some(&open @ ('{' | '[')) => {
                    let close = if open == '{' { '}' } else { ']' };
                    i += 1;
                    while i < chars.len() && chars[i] != close {
                        value.push(chars[i]);
                        i += 1;
                    }
                    i += 1;
                }
                _ => {
                    while i < chars.len() && !chars[i].is_whitespace() {
                        value.push(chars[i]);
                        i += 1;
                    }
                }
            }
            if !key.is_empty() {
                pairs.push((key, value));
            }
        } else {
            i = after_key;
            if key.is_empty() {
                // A stray `=`: step over it.
                i += 1;
            } else {
                pairs.push((key, "T".to_string()));
            }
        }
    }
    pairs
}

/// What the columns of a row are.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Layout {
    /// `X x y z …`: at least four columns.
    Plain,
    /// From `Properties=`: the total column count, where each part starts.
    Extended {
        columns: usize,
        species: Option<usize>,
        pos: usize,
        scalars: Vec<(String, usize)>,
    },
}

pub(super) fn parse_properties(spec: &str) -> Result<Layout, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let triples = parts.chunks_exact(3);
    if parts.is_empty() || !triples.remainder().is_empty() {
        return Err(format!(
            "Properties=`{spec}`: expected name:type:count triples"
        ));
    }
    let (mut columns, mut species, mut pos, mut scalars) = (0usize, None, None, Vec::new());
    for triple in triples {
        let (name, kind, count) = (triple[0], triple[1], triple[2]);
        let count: usize = match count.parse() {
            Ok(c) if (1..=1_000_000).contains(&c) => c,
            _ => {
                return Err(format!(
                    "Properties=`{spec}`: expected a column count ≥ 1 for `{name}`, found `{count}`"
                ))
            }
        };
        if !matches!(kind, "S" | "R" | "I" | "L") {
            return Err(format!(
                "Properties=`{spec}`: expected type S, R, I or L for `{name}`, found `{kind}`"
            ));
        }
        match (name, kind, count) {
            ("pos", "R", 3) => pos = Some(columns),
            ("pos", ..) => {
                return Err(format!(
                    "Properties=`{spec}`: expected pos:R:3, found pos:{kind}:{count}"
                ))
            }
            ("species", "S", 1) => species = Some(columns),
            (_, "R", 1) => scalars.push((name.to_string(), columns)),
            _ => {}
        }
        columns += count;
    }
    let pos = pos.ok_or_else(|| format!("Properties=`{spec}`: no pos:R:3 column"))?;
    Ok(Layout::Extended {
        columns,
        species,
        pos,
        scalars,
    })
}
