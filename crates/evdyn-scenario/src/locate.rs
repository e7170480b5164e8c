//! Finds the line and column of a dotted key path (`vehicle.mass_kg`) in block-style YAML,
//! so that errors found after parsing (range checks) still point at the line.
//!
//! serde gives positions only for syntax and type errors; range validation happens on the
//! typed values afterwards. This walks the source once, tracking the indentation of mapping
//! keys; flow mappings (`{a: 1}`) are searched by key name on the line of their parent.

/// 1-based (line, column) of the key at `path`, if found.
pub fn locate(src: &str, path: &str) -> Option<(usize, usize)> {
    let parts: Vec<&str> = path.split('.').filter(|p| !p.is_empty()).collect();
    locate_keys(src, &parts)
}

/// 1-based (line, column) of the key at the path of keys `parts`, each a whole key (a sweep
/// file's `vary:` keys are dotted paths themselves: `["vary", "vehicle.mass_kg"]`), if found.
pub fn locate_keys(src: &str, parts: &[&str]) -> Option<(usize, usize)> {
    if parts.is_empty() {
        return None;
    }
    // stack of (indent, key) of the enclosing block keys
    let mut stack: Vec<(usize, String)> = Vec::new();
    let mut best: Option<(usize, usize, usize)> = None; // (depth matched, line, col)
    for (ln, raw) in src.lines().enumerate() {
        let line = raw.split(" #").next().unwrap_or(raw);
        let trimmed = line.trim_start();
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with('-') {
            continue;
        }
        let indent = line.len() - trimmed.len();
        let Some(colon) = trimmed.find(':') else {
            continue;
        };
        let key = trimmed[..colon].trim().trim_matches('"').trim_matches('\'').to_string();
        while stack.last().is_some_and(|(i, _)| *i >= indent) {
            stack.pop();
        }
        stack.push((indent, key));
        let depth = stack.iter().zip(parts.iter()).take_while(|((_, k), p)| k == *p).count();
        if depth == stack.len() && depth > best.map_or(0, |b| b.0) {
            best = Some((depth, ln + 1, indent + 1));
            if depth == parts.len() {
                break;
            }
            // flow mapping on this line holding the rest of the path
            let rest = &trimmed[colon + 1..];
            if let Some(pos) = rest.find(&format!("{}:", parts[depth])) {
                if depth + 1 == parts.len() {
                    best = Some((depth + 1, ln + 1, indent + colon + 2 + pos));
                    break;
                }
            }
        }
    }
    best.map(|(_, l, c)| (l, c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_keys() {
        let src =
            "name: x\nvehicle:\n  mass_kg: -1\n  wheelbase_m: 2\nroad:\n  mu: 0\nintegrator: {method: rk4, dt: 0}\n";
        assert_eq!(locate(src, "vehicle.mass_kg"), Some((3, 3)));
        assert_eq!(locate(src, "road.mu"), Some((6, 3)));
        let sweep = "base: paper/brake_rl\nvary:\n  vehicle.mass_kg: 1300..1600:100\n  vehicle.cg_height_m: 0.5,0.6\n";
        assert_eq!(locate_keys(sweep, &["vary", "vehicle.cg_height_m"]), Some((4, 3)));
        let flow = "vary: {vehicle.mass_kg: 1300..1600:100, vehicle.cg_height_m: 0.5}\n";
        assert_eq!(locate_keys(flow, &["vary", "vehicle.cg_height_m"]), Some((1, 41)));
        assert_eq!(locate(src, "integrator.dt"), Some((7, 27)));
        // a missing leaf points at its parent
        assert_eq!(locate(src, "vehicle.cg_height_m"), Some((2, 1)));
        assert_eq!(locate(src, "nothing"), None);
    }
}
