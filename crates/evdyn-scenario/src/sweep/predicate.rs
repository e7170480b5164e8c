//! The predicates of a boundary search (`--until`, [`super::find`]): a small boolean language
//! over the columns of a sweep's summary, type-checked against those columns before any run.
//!
//! Grammar (keywords are lower case; names are summary column names):
//!
//! ```text
//! pred  := or
//! or    := and ("or" and)*
//! and   := unary ("and" unary)*
//! unary := "not" unary | "(" pred ")" | FLAG | num OP num
//! num   := NUMBER | NAME | "abs" "(" num ")" | "-" num
//! OP    := "<" | "<=" | ">" | ">=" | "==" | "!="
//! ```
//!
//! `FLAG` is a boolean column (`unstable`, `controllable`, `gates_passed`, ...), `NAME` a
//! numeric one (a metric such as `lat_dev_max_m`, or an axis column). A boolean column used as
//! a number, a number used as a flag, a text column or an unknown name is refused naming the
//! token.
//!
//! Empty cells (a metric a run does not have: a failed or infeasible row, `lane_exit_s` of a
//! run that stays in its lane, `gates_passed` off an ISO path) are *unknown*, and the logic is
//! Kleene's three-valued one: a comparison with an unknown number is unknown, `not unknown` is
//! unknown, `false and unknown` is false, `true or unknown` is true. A predicate that comes out
//! unknown does **not** hold.

use super::summary::ColumnType;

/// A predicate refused before any run: the offending token and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{token:?}: {reason}")]
pub struct PredicateError {
    /// The token (a name, an operator, or `end of input`).
    pub token: String,
    /// What is wrong.
    pub reason: String,
}

fn perr(token: &str, reason: impl Into<String>) -> PredicateError {
    PredicateError {
        token: token.into(),
        reason: reason.into(),
    }
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

impl Op {
    fn apply(self, a: f64, b: f64) -> bool {
        match self {
            Op::Lt => a < b,
            Op::Le => a <= b,
            Op::Gt => a > b,
            Op::Ge => a >= b,
            Op::Eq => a == b,
            Op::Ne => a != b,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Num {
    Lit(f64),
    /// A numeric column by index.
    Col(usize),
    Abs(Box<Num>),
    Neg(Box<Num>),
}

#[derive(Clone, Debug, PartialEq)]
enum Expr {
    /// A boolean column by index.
    Flag(usize),
    Not(Box<Expr>),
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
    Cmp(Num, Op, Num),
}

/// A compiled predicate.
#[derive(Clone, Debug, PartialEq)]
pub struct Predicate {
    text: String,
    expr: Expr,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Name(String),
    Number(f64),
    Op(Op),
    LParen,
    RParen,
    Minus,
}

fn tok_text(t: &Tok) -> String {
    match t {
        Tok::Name(n) => n.clone(),
        Tok::Number(v) => format!("{v}"),
        Tok::Op(o) => match o {
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
            Op::Eq => "==",
            Op::Ne => "!=",
        }
        .into(),
        Tok::LParen => "(".into(),
        Tok::RParen => ")".into(),
        Tok::Minus => "-".into(),
    }
}

fn lex(text: &str) -> Result<Vec<(Tok, String)>, PredicateError> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let tok = if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.') {
                i += 1;
            }
            Tok::Name(text[start..i].to_string())
        } else if c.is_ascii_digit() || c == b'.' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'.') {
                // an exponent's sign
                i += 1;
                if i < b.len() && (b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E') {
                    i += 1;
                }
            }
            let s = &text[start..i];
            Tok::Number(
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| perr(s, "not a number"))?,
            )
        } else {
            let two = text.get(i..i + 2).unwrap_or("");
            let (t, n) = match two {
                "<=" => (Tok::Op(Op::Le), 2),
                ">=" => (Tok::Op(Op::Ge), 2),
                "==" => (Tok::Op(Op::Eq), 2),
                "!=" => (Tok::Op(Op::Ne), 2),
                _ => match c {
                    b'<' => (Tok::Op(Op::Lt), 1),
                    b'>' => (Tok::Op(Op::Gt), 1),
                    b'(' => (Tok::LParen, 1),
                    b')' => (Tok::RParen, 1),
                    b'-' => (Tok::Minus, 1),
                    _ => {
                        let ch = text[i..].chars().next().unwrap_or('?');
                        let hint = match ch {
                            '=' => " (equality is ==)",
                            '&' | '|' | '!' => " (write and, or, not)",
                            _ => "",
                        };
                        return Err(perr(&ch.to_string(), format!("unexpected character{hint}")));
                    }
                },
            };
            i += n;
            t
        };
        out.push((tok, text[start..i].to_string()));
    }
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<(Tok, String)>,
    pos: usize,
    columns: &'a [(String, ColumnType)],
}

const END: &str = "end of input";

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }

    fn peek_at(&self, k: usize) -> Option<&Tok> {
        self.toks.get(self.pos + k).map(|t| &t.0)
    }

    fn here(&self) -> String {
        self.toks.get(self.pos).map_or(END.to_string(), |t| t.1.clone())
    }

    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).map(|t| t.0.clone());
        self.pos += 1;
        t
    }

    fn keyword(&self, k: &str) -> bool {
        matches!(self.peek(), Some(Tok::Name(n)) if n == k)
    }

    fn column(&self, name: &str) -> Result<(usize, ColumnType), PredicateError> {
        match self.columns.iter().position(|c| c.0 == name) {
            Some(i) => Ok((i, self.columns[i].1)),
            None => {
                let mut names: Vec<&str> = self
                    .columns
                    .iter()
                    .filter(|c| c.1 != ColumnType::Text)
                    .map(|c| c.0.as_str())
                    .collect();
                names.sort_unstable();
                let driver = if ["controllable", "gates_passed", "iso11270_ok"].contains(&name) {
                    " (the driver metrics need a scenario with a driver:)"
                } else {
                    ""
                };
                Err(perr(
                    name,
                    format!("unknown metric{driver}; this sweep's summary has: {}", names.join(", ")),
                ))
            }
        }
    }

    fn or(&mut self) -> Result<Expr, PredicateError> {
        let mut e = self.and()?;
        while self.keyword("or") {
            self.pos += 1;
            e = Expr::Or(Box::new(e), Box::new(self.and()?));
        }
        Ok(e)
    }

    fn and(&mut self) -> Result<Expr, PredicateError> {
        let mut e = self.unary()?;
        while self.keyword("and") {
            self.pos += 1;
            e = Expr::And(Box::new(e), Box::new(self.unary()?));
        }
        Ok(e)
    }

    fn unary(&mut self) -> Result<Expr, PredicateError> {
        if self.keyword("not") {
            self.pos += 1;
            return Ok(Expr::Not(Box::new(self.unary()?)));
        }
        if self.peek() == Some(&Tok::LParen) {
            self.pos += 1;
            let e = self.or()?;
            if self.peek() != Some(&Tok::RParen) {
                return Err(perr(&self.here(), "expected )"));
            }
            self.pos += 1;
            return Ok(e);
        }
        // a flag on its own, unless a comparison follows (then it is refused as a number)
        if let Some(Tok::Name(n)) = self.peek() {
            let n = n.clone();
            if !["abs", "and", "or", "not"].contains(&n.as_str()) {
                let (i, t) = self.column(&n)?;
                if t == ColumnType::OptBool {
                    if let Some(Tok::Op(_)) = self.peek_at(1) {
                        return Err(perr(
                            &n,
                            "a boolean metric cannot be compared with a number (use it alone, or with not)",
                        ));
                    }
                    self.pos += 1;
                    return Ok(Expr::Flag(i));
                }
            }
        }
        let first = self.here();
        let a = self.num()?;
        let op = match self.peek() {
            Some(Tok::Op(o)) => *o,
            _ => {
                let reason = if let Num::Col(_) = a {
                    "a number is not a condition: compare it, e.g. NAME < 1.0"
                } else {
                    "expected a comparison (<, <=, >, >=, ==, !=)"
                };
                let tok = if matches!(a, Num::Col(_)) { first } else { self.here() };
                return Err(perr(&tok, reason));
            }
        };
        self.pos += 1;
        let b = self.num()?;
        Ok(Expr::Cmp(a, op, b))
    }

    fn num(&mut self) -> Result<Num, PredicateError> {
        let here = self.here();
        match self.next() {
            Some(Tok::Number(v)) => Ok(Num::Lit(v)),
            Some(Tok::Minus) => Ok(Num::Neg(Box::new(self.num()?))),
            Some(Tok::Name(n)) if n == "abs" => {
                if self.next() != Some(Tok::LParen) {
                    self.pos -= 1;
                    return Err(perr(&self.here(), "expected ( after abs"));
                }
                let inner = self.num()?;
                if self.next() != Some(Tok::RParen) {
                    self.pos -= 1;
                    return Err(perr(&self.here(), "expected )"));
                }
                Ok(Num::Abs(Box::new(inner)))
            }
            Some(Tok::Name(n)) if ["and", "or", "not"].contains(&n.as_str()) => {
                Err(perr(&n, "expected a number or a metric name"))
            }
            Some(Tok::Name(n)) => {
                let (i, t) = self.column(&n)?;
                match t {
                    ColumnType::Number | ColumnType::OptNumber => Ok(Num::Col(i)),
                    ColumnType::OptBool => Err(perr(&n, "a boolean metric is not a number")),
                    ColumnType::Text => Err(perr(&n, "a text column, not a metric")),
                }
            }
            Some(t) => Err(perr(&tok_text(&t), "expected a number or a metric name")),
            None => Err(perr(&here, "expected a number or a metric name")),
        }
    }
}

impl Predicate {
    /// Parses `text` and checks it against a summary's `columns` (names and types, as
    /// [`super::summary::columns`] gives them).
    ///
    /// # Errors
    /// A syntax error, an unknown name, or a type error, naming the token.
    pub fn parse(text: &str, columns: &[(String, ColumnType)]) -> Result<Predicate, PredicateError> {
        let toks = lex(text)?;
        if toks.is_empty() {
            return Err(perr(END, "empty predicate"));
        }
        let mut p = Parser { toks, pos: 0, columns };
        let expr = p.or()?;
        if p.pos < p.toks.len() {
            return Err(perr(&p.here(), "unexpected after the end of the predicate"));
        }
        Ok(Predicate {
            text: text.trim().to_string(),
            expr,
        })
    }

    /// The predicate as written.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Evaluates on one summary row's cells (in the columns' order): `Some(true)` holds,
    /// `Some(false)` does not, `None` is unknown (an empty cell decided it).
    pub fn eval(&self, cells: &[impl AsRef<str>]) -> Option<bool> {
        eval(&self.expr, cells)
    }

    /// Whether it holds on a row: true only when [`Predicate::eval`] is `Some(true)`.
    pub fn holds(&self, cells: &[impl AsRef<str>]) -> bool {
        self.eval(cells) == Some(true)
    }
}

fn cell<S: AsRef<str>>(cells: &[S], i: usize) -> &str {
    cells.get(i).map_or("", |c| c.as_ref().trim())
}

fn num<S: AsRef<str>>(n: &Num, cells: &[S]) -> Option<f64> {
    match n {
        Num::Lit(v) => Some(*v),
        Num::Col(i) => cell(cells, *i).parse::<f64>().ok().filter(|v| !v.is_nan()),
        Num::Abs(a) => num(a, cells).map(f64::abs),
        Num::Neg(a) => num(a, cells).map(|v| -v),
    }
}

fn eval<S: AsRef<str>>(e: &Expr, cells: &[S]) -> Option<bool> {
    match e {
        Expr::Flag(i) => match cell(cells, *i) {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        },
        Expr::Not(a) => eval(a, cells).map(|v| !v),
        Expr::And(a, b) => match (eval(a, cells), eval(b, cells)) {
            (Some(false), _) | (_, Some(false)) => Some(false),
            (Some(true), Some(true)) => Some(true),
            _ => None,
        },
        Expr::Or(a, b) => match (eval(a, cells), eval(b, cells)) {
            (Some(true), _) | (_, Some(true)) => Some(true),
            (Some(false), Some(false)) => Some(false),
            _ => None,
        },
        Expr::Cmp(a, op, b) => Some(op.apply(num(a, cells)?, num(b, cells)?)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cols() -> Vec<(String, ColumnType)> {
        [
            ("run_id", ColumnType::Text),
            ("mu", ColumnType::Number),
            ("lat_dev_max_m", ColumnType::OptNumber),
            ("yaw_rate_1s_deg_s", ColumnType::OptNumber),
            ("unstable", ColumnType::OptBool),
            ("controllable", ColumnType::OptBool),
        ]
        .iter()
        .map(|(n, t)| ((*n).to_string(), *t))
        .collect()
    }

    fn holds(p: &str, row: [&str; 6]) -> Option<bool> {
        Predicate::parse(p, &cols()).unwrap().eval(&row)
    }

    #[test]
    fn evaluates_comparisons_flags_and_logic() {
        let row = ["x", "0.5", "-1.2", "3.5", "false", "true"];
        assert_eq!(holds("abs(lat_dev_max_m) < 1.0125", row), Some(false));
        assert_eq!(holds("abs(lat_dev_max_m) >= 1.2", row), Some(true));
        assert_eq!(holds("lat_dev_max_m < -1", row), Some(true));
        assert_eq!(holds("yaw_rate_1s_deg_s >= 3", row), Some(true));
        assert_eq!(holds("not unstable", row), Some(true));
        assert_eq!(holds("controllable and not (unstable or mu > 0.4)", row), Some(false));
        assert_eq!(holds("unstable or mu == 0.5", row), Some(true));
        assert_eq!(holds("not not controllable", row), Some(true));
        assert_eq!(holds("mu != 5e-1", row), Some(false));
        // and binds tighter than or
        assert_eq!(holds("controllable or unstable and unstable", row), Some(true));
    }

    #[test]
    fn empty_cells_are_unknown_and_unknown_does_not_hold() {
        let row = ["x", "0.5", "", "", "", "true"];
        assert_eq!(holds("abs(lat_dev_max_m) < 1", row), None);
        assert_eq!(holds("not unstable", row), None);
        assert_eq!(holds("not (lat_dev_max_m < 1)", row), None);
        assert_eq!(holds("unstable or controllable", row), Some(true));
        assert_eq!(holds("unstable and not controllable", row), Some(false));
        let p = Predicate::parse("not unstable", &cols()).unwrap();
        assert!(!p.holds(&row));
    }

    #[test]
    fn bad_predicates_name_the_token() {
        for (p, token, why) in [
            ("lat_dev_max", "lat_dev_max", "unknown metric"),
            ("unstable < 3", "unstable", "boolean metric cannot be compared"),
            ("abs(unstable) < 1", "unstable", "not a number"),
            ("lat_dev_max_m", "lat_dev_max_m", "not a condition"),
            ("lat_dev_max_m and unstable", "lat_dev_max_m", "not a condition"),
            ("run_id < 3", "run_id", "text column"),
            ("mu < ", END, "expected a number"),
            ("(unstable", END, "expected )"),
            ("unstable unstable", "unstable", "unexpected after"),
            ("mu = 3", "=", "=="),
            ("unstable && controllable", "&", "and, or, not"),
            ("", END, "empty"),
            ("controllable_x", "controllable_x", "unknown metric"),
            ("mu < 1e", "1e", "not a number"),
        ] {
            let e = Predicate::parse(p, &cols()).unwrap_err();
            assert_eq!(e.token, token, "{p}: {e}");
            assert!(e.reason.contains(why), "{p}: {e}");
        }
        let e = Predicate::parse("gates_passed", &cols()).unwrap_err();
        assert!(e.reason.contains("driver"), "{e}");
    }
}
