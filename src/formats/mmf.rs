//! HTK master macro files (MMF): model definitions in HTK's text format.
//!
//! Read: `~o` global options (`<VecSize>`, `<StreamInfo> 1 n`, a parameter
//! kind such as `<USER>`, `<DiagC>`, `<NullD>`), `~v "varFloor1"` (the
//! variance floor, into [`ModelSet::var_floor`]), `~h` models between
//! `<BeginHMM>` and `<EndHMM>` with `<NumStates>` (counting the two
//! non-emitting states), `<State> i`, `<NumMixes>`, `<Mixture> m w`,
//! `<Mean>`, `<Variance>`, `<GConst>` and `<TransP>`; and the shared macros
//! HTK writes after tying: `~t` transition matrices, `~s` states, `~m`
//! mixture components, `~u` means and `~v` variances, each defined before use
//! and copied into every model that names it (grasplab's models do not share
//! parameters). Keywords are case-insensitive, as in HTK.
//!
//! `<GConst>` is read and ignored: the engine recomputes it from the
//! variances ([`Gaussian::new`]), which is what HTK does after re-estimation
//! too, so a stale or rounded value in a file cannot disagree with the
//! densities actually used. It is always written.
//!
//! Refused with [`FormatError::Unsupported`]: several streams, full or
//! inverse covariances, transforms, tied mixtures, discrete densities,
//! duration models, and the macro types that go with them.
//!
//! Written: every model of a [`ModelSet`] inline (no sharing), a `~o` header
//! and `~v "varFloor1"` when the set has a floor. Numbers are written with
//! the shortest decimal form that reads back to the same `f64`, in HTK's
//! exponent layout (`-1.234560e+00`), so a round trip is exact.

use super::error::{read_text, write_bytes, FormatError, Result};
use super::htk_param::ParmKind;
use crate::model::{ClassDef, ClassInventory, ClassRole, Gaussian, Hmm, Mixture, ModelSet, TransMatrix};
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::Path;

/// The name HTK gives the variance floor macro of stream 1.
pub const VAR_FLOOR_MACRO: &str = "varFloor1";

/// The global options of an MMF (`~o`), as far as grasplab uses them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GlobalOptions {
    /// `<VecSize>` (or the width of the single stream in `<StreamInfo>`).
    pub vec_size: Option<usize>,
    /// The parameter kind the models were trained on (`<USER>`...).
    pub parm_kind: Option<ParmKind>,
}

/// A loaded MMF: its options and its models.
#[derive(Debug, Clone, PartialEq)]
pub struct Mmf {
    /// The global options found in the file.
    pub options: GlobalOptions,
    /// The models, the inventory built for them and the variance floor.
    pub set: ModelSet,
}

/// What a token is.
#[derive(Debug, Clone, PartialEq)]
enum Tok {
    /// `<Keyword>`, upper-cased.
    Key(String),
    /// `~x`: the start of a macro of type `x`.
    Macro(char),
    /// A quoted string.
    Str(String),
    /// Anything else: a number or an unquoted name.
    Word(String),
}

/// A token and where it starts.
#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    line: usize,
    col: usize,
}

/// Splits MMF text into tokens. HTK writes keywords back to back
/// (`<VECSIZE> 39<NULLD><USER>`), so `<` ends a word.
fn lex(file: &str, text: &str) -> Result<(Vec<Token>, (usize, usize))> {
    let mut toks = Vec::new();
    let (mut line, mut col) = (1usize, 1usize);
    let mut chars = text.chars().peekable();
    // Advances over one character, tracking the position.
    let step = |c: char, line: &mut usize, col: &mut usize| {
        if c == '\n' {
            *line += 1;
            *col = 1;
        } else {
            *col += 1;
        }
    };
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() {
            step(c, &mut line, &mut col);
            chars.next();
            continue;
        }
        let (l0, c0) = (line, col);
        let tok = match c {
            '<' => {
                chars.next();
                step(c, &mut line, &mut col);
                let mut k = String::new();
                loop {
                    match chars.next() {
                        Some('>') => {
                            step('>', &mut line, &mut col);
                            break;
                        }
                        Some(d) if !d.is_whitespace() && d != '<' => {
                            step(d, &mut line, &mut col);
                            k.push(d.to_ascii_uppercase());
                        }
                        _ => return Err(FormatError::text(file, l0, c0, "keyword not closed by '>'")),
                    }
                }
                if k.is_empty() {
                    return Err(FormatError::text(file, l0, c0, "empty keyword <>"));
                }
                Tok::Key(k)
            }
            '~' => {
                chars.next();
                step(c, &mut line, &mut col);
                match chars.next() {
                    Some(d) if d.is_ascii_alphabetic() => {
                        step(d, &mut line, &mut col);
                        Tok::Macro(d.to_ascii_lowercase())
                    }
                    _ => return Err(FormatError::text(file, l0, c0, "'~' must be followed by a macro type letter")),
                }
            }
            '"' => {
                chars.next();
                step(c, &mut line, &mut col);
                let mut s = String::new();
                loop {
                    match chars.next() {
                        Some('"') => {
                            step('"', &mut line, &mut col);
                            break;
                        }
                        Some('\\') => {
                            step('\\', &mut line, &mut col);
                            match chars.next() {
                                Some(e) => {
                                    step(e, &mut line, &mut col);
                                    s.push(e);
                                }
                                None => return Err(FormatError::text(file, l0, c0, "unterminated string")),
                            }
                        }
                        Some(d) => {
                            step(d, &mut line, &mut col);
                            s.push(d);
                        }
                        None => return Err(FormatError::text(file, l0, c0, "unterminated string")),
                    }
                }
                Tok::Str(s)
            }
            _ => {
                let mut w = String::new();
                while let Some(&d) = chars.peek() {
                    if d.is_whitespace() || d == '<' || d == '"' {
                        break;
                    }
                    step(d, &mut line, &mut col);
                    w.push(d);
                    chars.next();
                }
                Tok::Word(w)
            }
        };
        toks.push(Token { tok, line: l0, col: c0 });
    }
    Ok((toks, (line, col)))
}

/// A macro's value.
#[derive(Debug, Clone)]
enum Macro {
    Mean(Vec<f64>),
    Var(Vec<f64>),
    Pdf(Gaussian),
    State(Mixture),
    Trans(TransMatrix),
}

impl Macro {
    /// What HTK calls the macro type, for messages.
    fn kind(&self) -> char {
        match self {
            Macro::Mean(_) => 'u',
            Macro::Var(_) => 'v',
            Macro::Pdf(_) => 'm',
            Macro::State(_) => 's',
            Macro::Trans(_) => 't',
        }
    }

    /// How many numbers a copy of the macro holds.
    fn numbers(&self) -> usize {
        match self {
            Macro::Mean(v) | Macro::Var(v) => v.len(),
            Macro::Pdf(g) => 2 * g.dim(),
            Macro::State(m) => m.components.iter().map(|g| 2 * g.dim() + 1).sum(),
            Macro::Trans(t) => t.size() * t.size(),
        }
    }
}

/// A recursive-descent parser over the tokens of one file.
struct Parser<'a> {
    file: &'a str,
    toks: Vec<Token>,
    pos: usize,
    end: (usize, usize),
    macros: HashMap<(char, String), Macro>,
    options: GlobalOptions,
    var_floor: Option<Vec<f64>>,
    models: Vec<Hmm>,
    /// Numbers macro uses may still copy. Every use copies its macro (models
    /// do not share parameters), so a big macro used on every line would
    /// grow quadratically with the file; the budget keeps memory linear.
    copy_budget: usize,
}

/// Macro uses may copy this many numbers per token of the file...
const COPY_NUMBERS_PER_TOKEN: usize = 16;
/// ...plus this many (a quarter million: far more than a glove model set holds).
const COPY_NUMBERS_SLACK: usize = 1 << 18;

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.tok)
    }

    /// The position of the next token (or of the end of the file).
    fn here(&self) -> (usize, usize) {
        self.toks.get(self.pos).map_or(self.end, |t| (t.line, t.col))
    }

    /// An error at the next token.
    fn err(&self, reason: impl Into<String>) -> FormatError {
        let (l, c) = self.here();
        FormatError::text(self.file, l, c, reason)
    }

    /// An error at the previous token (the one just consumed).
    fn err_prev(&self, reason: impl Into<String>) -> FormatError {
        let t = self.pos.checked_sub(1).and_then(|p| self.toks.get(p));
        let (l, c) = t.map_or(self.end, |t| (t.line, t.col));
        FormatError::text(self.file, l, c, reason)
    }

    /// A refusal of an unsupported feature at the next token.
    fn unsupported(&self, feature: impl Into<String>) -> FormatError {
        let (l, c) = self.here();
        FormatError::unsupported(self.file, format!("line {l}, column {c}"), feature)
    }

    fn describe(t: Option<&Tok>) -> String {
        match t {
            None => "the end of the file".into(),
            Some(Tok::Key(k)) => format!("<{k}>"),
            Some(Tok::Macro(c)) => format!("~{c}"),
            Some(Tok::Str(s)) => format!("\"{s}\""),
            Some(Tok::Word(w)) => format!("{w:?}"),
        }
    }

    /// True (and consumes it) when the next token is the keyword `k`.
    fn eat_key(&mut self, k: &str) -> bool {
        if matches!(self.peek(), Some(Tok::Key(x)) if x == k) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn expect_key(&mut self, k: &str) -> Result<()> {
        if self.eat_key(k) {
            Ok(())
        } else {
            Err(self.err(format!("expected <{k}>, found {}", Self::describe(self.peek()))))
        }
    }

    /// A macro name: quoted or bare.
    fn name(&mut self) -> Result<String> {
        match self.peek() {
            Some(Tok::Str(s)) | Some(Tok::Word(s)) => {
                let s = s.clone();
                self.pos += 1;
                Ok(s)
            }
            other => Err(self.err(format!("expected a macro name, found {}", Self::describe(other)))),
        }
    }

    fn number(&mut self) -> Result<f64> {
        match self.peek() {
            Some(Tok::Word(w)) => match w.parse::<f64>() {
                Ok(v) if v.is_finite() => {
                    self.pos += 1;
                    Ok(v)
                }
                _ => Err(self.err(format!("expected a finite number, found {w:?}"))),
            },
            other => Err(self.err(format!("expected a number, found {}", Self::describe(other)))),
        }
    }

    fn count(&mut self) -> Result<usize> {
        match self.peek() {
            Some(Tok::Word(w)) => match w.parse::<usize>() {
                Ok(v) => {
                    self.pos += 1;
                    Ok(v)
                }
                _ => Err(self.err(format!("expected a non-negative integer, found {w:?}"))),
            },
            other => Err(self.err(format!("expected an integer, found {}", Self::describe(other)))),
        }
    }

    /// `n` numbers. The count is checked against the tokens left before
    /// anything is allocated for them.
    fn numbers(&mut self, n: usize) -> Result<Vec<f64>> {
        if n > self.toks.len() - self.pos {
            return Err(self.err(format!("{n} numbers announced but the file ends before")));
        }
        (0..n).map(|_| self.number()).collect()
    }

    /// A vector `n v1 .. vn` after its keyword, checked against `<VecSize>`.
    fn vector(&mut self, what: &str) -> Result<Vec<f64>> {
        let n = self.count()?;
        if let Some(d) = self.options.vec_size {
            if n != d {
                return Err(self.err_prev(format!("{what} of size {n} but <VecSize> is {d}")));
            }
        }
        self.numbers(n)
    }

    /// A defined macro of type `kind`, by name.
    fn lookup(&mut self, kind: char) -> Result<Macro> {
        let name = self.name()?;
        let Some(m) = self.macros.get(&(kind, name.clone())) else {
            return Err(self.err_prev(format!("macro ~{kind} \"{name}\" used before it is defined")));
        };
        let size = m.numbers();
        if size > self.copy_budget {
            return Err(self.err_prev(format!(
                "macro ~{kind} \"{name}\" is used so often that the models would hold more than {} copied \
                 numbers; grasplab copies shared macros into every model",
                COPY_NUMBERS_PER_TOKEN * self.toks.len() + COPY_NUMBERS_SLACK
            )));
        }
        let m = m.clone();
        self.copy_budget -= size;
        Ok(m)
    }

    /// Global options, in `~o` or at the start of a model. Returns how many.
    fn options(&mut self) -> Result<usize> {
        let mut n = 0;
        while let Some(Tok::Key(k)) = self.peek() {
            let k = k.clone();
            match k.as_str() {
                "VECSIZE" => {
                    self.pos += 1;
                    let v = self.count()?;
                    self.set_vec_size(v)?;
                }
                "STREAMINFO" => {
                    self.pos += 1;
                    let s = self.count()?;
                    if s != 1 {
                        return Err(self.unsupported(format!("{s} streams (only one)")));
                    }
                    let v = self.count()?;
                    self.set_vec_size(v)?;
                }
                "DIAGC" | "NULLD" => self.pos += 1,
                "HMMSETID" => {
                    self.pos += 1;
                    self.name()?;
                }
                "INVDIAGC" | "FULLC" | "LLTC" | "XFORMC" => {
                    return Err(self.unsupported(format!("covariance kind <{k}> (only <DiagC>)")))
                }
                "POISSOND" | "GAMMAD" | "GEND" => return Err(self.unsupported(format!("duration kind <{k}>"))),
                "MSDINFO" => return Err(self.unsupported("multi-space distributions (<MSDInfo>)")),
                _ => match ParmKind::parse(&k) {
                    Some(kind) => {
                        self.pos += 1;
                        self.options.parm_kind = Some(kind);
                    }
                    None => break,
                },
            }
            n += 1;
        }
        Ok(n)
    }

    fn set_vec_size(&mut self, v: usize) -> Result<()> {
        match self.options.vec_size {
            Some(d) if d != v => Err(self.err_prev(format!("vector size {v} contradicts the earlier {d}"))),
            _ => {
                self.options.vec_size = Some(v);
                Ok(())
            }
        }
    }

    /// A mean: `~u "name"` or `<Mean> n ...`.
    fn mean(&mut self) -> Result<Vec<f64>> {
        if self.peek() == Some(&Tok::Macro('u')) {
            self.pos += 1;
            return match self.lookup('u')? {
                Macro::Mean(m) => Ok(m),
                m => Err(self.err_prev(format!("not a mean macro (~{})", m.kind()))),
            };
        }
        self.expect_key("MEAN")?;
        self.vector("<Mean>")
    }

    /// Variances: `~v "name"` or `<Variance> n ...`.
    fn variance(&mut self) -> Result<Vec<f64>> {
        match self.peek() {
            Some(Tok::Macro('v')) => {
                self.pos += 1;
                match self.lookup('v')? {
                    Macro::Var(v) => Ok(v),
                    m => Err(self.err_prev(format!("not a variance macro (~{})", m.kind()))),
                }
            }
            Some(Tok::Key(k)) if matches!(k.as_str(), "INVCOVAR" | "LLTCOVAR" | "XFORM") => {
                Err(self.unsupported(format!("<{k}>: only diagonal variances")))
            }
            Some(Tok::Macro(c @ ('i' | 'c' | 'x'))) => {
                let c = *c;
                Err(self.unsupported(format!("~{c} macros: only diagonal variances")))
            }
            _ => {
                self.expect_key("VARIANCE")?;
                self.vector("<Variance>")
            }
        }
    }

    /// A mixture component: `~m "name"` or `[<RClass> n] mean variance [<GConst> g]`.
    fn pdf(&mut self) -> Result<Gaussian> {
        if self.peek() == Some(&Tok::Macro('m')) {
            self.pos += 1;
            return match self.lookup('m')? {
                Macro::Pdf(g) => Ok(g),
                m => Err(self.err_prev(format!("not a mixture component macro (~{})", m.kind()))),
            };
        }
        if self.eat_key("RCLASS") {
            self.count()?;
        }
        let mean = self.mean()?;
        let var = self.variance()?;
        if mean.len() != var.len() {
            return Err(self.err_prev(format!("mean of size {} but variance of size {}", mean.len(), var.len())));
        }
        if mean.is_empty() {
            return Err(self.err_prev("a Gaussian of dimension 0"));
        }
        if let Some(i) = var.iter().position(|v| *v <= 0.0) {
            return Err(self.err_prev(format!("variance {} is {} (must be positive)", i + 1, var[i])));
        }
        if self.eat_key("GCONST") {
            // Recomputed by Gaussian::new; see the module documentation.
            self.number()?;
        }
        Ok(Gaussian::new(mean, var))
    }

    /// A state's output density: `~s "name"` or its mixture.
    fn state(&mut self) -> Result<Mixture> {
        if self.peek() == Some(&Tok::Macro('s')) {
            self.pos += 1;
            return match self.lookup('s')? {
                Macro::State(m) => Ok(m),
                m => Err(self.err_prev(format!("not a state macro (~{})", m.kind()))),
            };
        }
        let mut declared = 1;
        if self.eat_key("NUMMIXES") {
            declared = self.count()?;
            if matches!(self.peek(), Some(Tok::Word(_))) {
                return Err(self.unsupported("mixture counts for several streams"));
            }
            if declared == 0 {
                return Err(self.err_prev("<NumMixes> 0"));
            }
        }
        if let Some(Tok::Key(k)) = self.peek() {
            if matches!(k.as_str(), "SWEIGHTS" | "TMIX" | "DPROB") {
                let k = k.clone();
                return Err(self.unsupported(format!("<{k}> (only continuous single-stream densities)")));
            }
        }
        if self.eat_key("STREAM") {
            let s = self.count()?;
            if s != 1 {
                return Err(self.unsupported(format!("stream {s} (only one stream)")));
            }
        }
        if !matches!(self.peek(), Some(Tok::Key(k)) if k == "MIXTURE") {
            let g = self.pdf()?;
            return Ok(Mixture::single(g));
        }
        let mut comps: BTreeMap<usize, (f64, Gaussian)> = BTreeMap::new();
        while self.eat_key("MIXTURE") {
            let m = self.count()?;
            if m == 0 || m > declared {
                return Err(self.err_prev(format!("mixture {m} outside 1..={declared}")));
            }
            let w = self.number()?;
            if w < 0.0 {
                return Err(self.err_prev(format!("negative mixture weight {w}")));
            }
            if comps.contains_key(&m) {
                return Err(self.err_prev(format!("mixture {m} defined twice")));
            }
            let g = self.pdf()?;
            comps.insert(m, (w, g));
        }
        let (weights, components) = comps.into_values().unzip();
        Ok(Mixture { weights, components })
    }

    /// A transition matrix: `~t "name"` or `<TransP> n ...`.
    fn transp(&mut self) -> Result<TransMatrix> {
        if self.peek() == Some(&Tok::Macro('t')) {
            self.pos += 1;
            return match self.lookup('t')? {
                Macro::Trans(t) => Ok(t),
                m => Err(self.err_prev(format!("not a transition macro (~{})", m.kind()))),
            };
        }
        self.expect_key("TRANSP")?;
        let n = self.count()?;
        let cells = n.checked_mul(n).ok_or_else(|| self.err_prev(format!("<TransP> {n} is too large")))?;
        let flat = self.numbers(cells)?;
        if let Some(v) = flat.iter().find(|v| **v < 0.0) {
            return Err(self.err_prev(format!("negative transition probability {v}")));
        }
        let rows: Vec<Vec<f64>> = flat.chunks(n.max(1)).map(<[f64]>::to_vec).collect();
        TransMatrix::from_rows(&rows).ok_or_else(|| self.err_prev("transition matrix is not square"))
    }

    /// A model from `<BeginHMM>` to `<EndHMM>`.
    fn hmm(&mut self, name: String) -> Result<Hmm> {
        self.expect_key("BEGINHMM")?;
        self.options()?;
        self.expect_key("NUMSTATES")?;
        let n = self.count()?;
        if n < 3 {
            return Err(self.err_prev(format!("<NumStates> {n}: needs at least one emitting state (3)")));
        }
        let mut states: BTreeMap<usize, Mixture> = BTreeMap::new();
        while self.eat_key("STATE") {
            let i = self.count()?;
            if i < 2 || i > n - 1 {
                return Err(self.err_prev(format!("state {i} outside the emitting states 2..={}", n - 1)));
            }
            if states.contains_key(&i) {
                return Err(self.err_prev(format!("state {i} defined twice")));
            }
            let m = self.state()?;
            states.insert(i, m);
        }
        let trans = self.transp()?;
        if trans.size() != n {
            return Err(self.err_prev(format!("<TransP> is {0}x{0} but <NumStates> is {n}", trans.size())));
        }
        if matches!(self.peek(), Some(Tok::Key(k)) if k == "DURATION") || self.peek() == Some(&Tok::Macro('d')) {
            return Err(self.unsupported("duration models"));
        }
        if let Some(missing) = (2..n).find(|i| !states.contains_key(i)) {
            return Err(self.err(format!("model {name:?}: state {missing} is not defined")));
        }
        self.expect_key("ENDHMM")?;
        let states: Vec<Mixture> = states.into_values().collect();
        let dims: Vec<usize> = states.iter().flat_map(|m| m.components.iter().map(Gaussian::dim)).collect();
        if dims.windows(2).any(|w| w[0] != w[1]) {
            return Err(self.err_prev(format!("model {name:?}: states of different dimensions")));
        }
        Ok(Hmm { name, states, trans })
    }

    /// Defines macro `(kind, name)`, refusing redefinitions.
    fn define(&mut self, kind: char, name: String, m: Macro) -> Result<()> {
        if self.macros.contains_key(&(kind, name.clone())) {
            return Err(self.err_prev(format!("macro ~{kind} \"{name}\" defined twice")));
        }
        self.macros.insert((kind, name), m);
        Ok(())
    }

    /// The whole file.
    fn file(&mut self, default_name: &str) -> Result<()> {
        while let Some(t) = self.peek().cloned() {
            match t {
                Tok::Macro('o') => {
                    self.pos += 1;
                    if self.options()? == 0 {
                        return Err(self.err("~o without any option"));
                    }
                }
                Tok::Macro(kind) => {
                    self.pos += 1;
                    if !matches!(kind, 'h' | 'v' | 'u' | 'm' | 's' | 't') {
                        return Err(self.err_prev(format!("macro type ~{kind} is not supported")));
                    }
                    let name = self.name()?;
                    match kind {
                        'h' => {
                            if self.models.iter().any(|m| m.name == name) {
                                return Err(self.err_prev(format!("model \"{name}\" defined twice")));
                            }
                            let h = self.hmm(name)?;
                            self.models.push(h);
                        }
                        'v' => {
                            self.expect_key("VARIANCE")?;
                            let v = self.vector("<Variance>")?;
                            if name == VAR_FLOOR_MACRO {
                                self.var_floor = Some(v.clone());
                            }
                            self.define('v', name, Macro::Var(v))?;
                        }
                        'u' => {
                            self.expect_key("MEAN")?;
                            let v = self.vector("<Mean>")?;
                            self.define('u', name, Macro::Mean(v))?;
                        }
                        'm' => {
                            let g = self.pdf()?;
                            self.define('m', name, Macro::Pdf(g))?;
                        }
                        's' => {
                            let s = self.state()?;
                            self.define('s', name, Macro::State(s))?;
                        }
                        _ => {
                            let t = self.transp()?;
                            self.define('t', name, Macro::Trans(t))?;
                        }
                    }
                }
                Tok::Key(k) if k == "BEGINHMM" => {
                    // A single model without ~h takes its name from the file, as in HTK.
                    let h = self.hmm(default_name.to_string())?;
                    self.models.push(h);
                }
                other => {
                    return Err(self.err(format!(
                        "expected a macro (~o, ~h, ~v...) or <BeginHMM>, found {}",
                        Self::describe(Some(&other))
                    )))
                }
            }
        }
        Ok(())
    }
}

/// The inventory for the models of a file: each model's class from
/// `known` when it is there, otherwise a grasp (what an unknown HTK model
/// most likely is in this project), in the file's model order.
fn inventory_for(models: &[Hmm], known: &ClassInventory) -> ClassInventory {
    let classes = models
        .iter()
        .map(|m| {
            known.get(&m.name).cloned().unwrap_or_else(|| ClassDef {
                name: m.name.clone(),
                role: ClassRole::Grasp,
                description: String::new(),
            })
        })
        .collect();
    ClassInventory { classes }
}

/// Reads an MMF held in memory; `name` names it in errors (and names a
/// model defined without `~h`). Model roles come from `inventory`; names it
/// does not hold are taken as grasps.
pub fn read_mmf_str(name: &str, text: &str, inventory: &ClassInventory) -> Result<Mmf> {
    let (toks, end) = lex(name, text)?;
    let mut p = Parser {
        file: name,
        toks,
        pos: 0,
        end,
        macros: HashMap::new(),
        options: GlobalOptions::default(),
        var_floor: None,
        models: Vec::new(),
        copy_budget: 0,
    };
    p.copy_budget = COPY_NUMBERS_PER_TOKEN.saturating_mul(p.toks.len()).saturating_add(COPY_NUMBERS_SLACK);
    let stem = Path::new(name).file_stem().map_or(name.to_string(), |s| s.to_string_lossy().into_owned());
    p.file(&stem)?;
    let dim = p.models.first().map(Hmm::dim);
    if let Some(d) = dim {
        if let Some(m) = p.models.iter().find(|m| m.dim() != d) {
            return Err(FormatError::text(
                name,
                end.0,
                end.1,
                format!("model {:?} has dimension {} but the first has {d}", m.name, m.dim()),
            ));
        }
        if let Some(f) = &p.var_floor {
            if f.len() != d {
                return Err(FormatError::text(
                    name,
                    end.0,
                    end.1,
                    format!("{VAR_FLOOR_MACRO} has size {} but the models {d}", f.len()),
                ));
            }
        }
    }
    let inventory = inventory_for(&p.models, inventory);
    Ok(Mmf { options: p.options, set: ModelSet { models: p.models, inventory, var_floor: p.var_floor } })
}

/// Reads an MMF from disk.
pub fn read_mmf_file(path: impl AsRef<Path>, inventory: &ClassInventory) -> Result<Mmf> {
    let path = path.as_ref();
    read_mmf_str(&path.display().to_string(), &read_text(path)?, inventory)
}

/// A number as HTK lays it out (`-1.234560e+00`), with as many digits as
/// the shortest exact representation needs (at least six after the point).
fn num(x: f64) -> String {
    let s = format!("{x:e}");
    let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
    let sign = if exp < 0 { '-' } else { '+' };
    format!("{int}.{frac:0<6}e{sign}{:02}", exp.abs())
}

/// A quoted macro name.
fn quoted(name: &str) -> Result<String> {
    if name.is_empty() || name.contains(['\n', '\r']) {
        return Err(FormatError::invalid(format!("model name {name:?}"), "empty or holds a line break"));
    }
    Ok(format!("\"{}\"", name.replace('\\', "\\\\").replace('"', "\\\"")))
}

/// Appends ` v1 v2 ...` and a newline.
fn vec_line(out: &mut String, v: &[f64]) {
    for x in v {
        out.push(' ');
        out.push_str(&num(*x));
    }
    out.push('\n');
}

/// Writes all models of a set as one MMF: a `~o` header with the parameter
/// kind, `~v "varFloor1"` when the set has a floor, then one `~h` per model.
pub fn write_mmf_string(set: &ModelSet, kind: ParmKind) -> Result<String> {
    let dim = match (set.models.first(), &set.var_floor) {
        (Some(m), _) => m.dim(),
        (None, Some(f)) => f.len(),
        (None, None) => 0,
    };
    let bad = |what: String, why: String| Err(FormatError::invalid(what, why));
    if let Some(f) = &set.var_floor {
        if f.len() != dim {
            return bad("the variance floor".into(), format!("size {} but the models have {dim}", f.len()));
        }
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let mut out = String::new();
    let _ = writeln!(out, "~o\n<STREAMINFO> 1 {dim}\n<VECSIZE> {dim}<NULLD><{kind}><DIAGC>");
    if let Some(f) = &set.var_floor {
        if !finite(f) {
            return bad("the variance floor".into(), "holds a value that is not finite".into());
        }
        let _ = writeln!(out, "~v \"{VAR_FLOOR_MACRO}\"\n<VARIANCE> {dim}");
        vec_line(&mut out, f);
    }
    for h in &set.models {
        let what = || format!("model {:?}", h.name);
        let n = h.states.len();
        if n == 0 || h.trans.size() != n + 2 {
            return bad(what(), format!("{n} emitting states and a {0}x{0} transition matrix", h.trans.size()));
        }
        let _ = writeln!(out, "~h {}\n<BEGINHMM>\n<NUMSTATES> {}", quoted(&h.name)?, n + 2);
        for (i, st) in h.states.iter().enumerate() {
            if st.components.is_empty() || st.weights.len() != st.components.len() {
                return bad(what(), format!("state {} has no valid mixture", i + 1));
            }
            let _ = writeln!(out, "<STATE> {}", i + 2);
            if st.components.len() > 1 {
                let _ = writeln!(out, "<NUMMIXES> {}", st.components.len());
            }
            for (m, (w, g)) in st.weights.iter().zip(&st.components).enumerate() {
                if g.dim() != dim || !finite(g.mean()) || !finite(g.var()) || !w.is_finite() {
                    return bad(what(), format!("state {} mixture {} is not finite of dimension {dim}", i + 1, m + 1));
                }
                if st.components.len() > 1 {
                    let _ = writeln!(out, "<MIXTURE> {} {}", m + 1, num(*w));
                }
                let _ = writeln!(out, "<MEAN> {dim}");
                vec_line(&mut out, g.mean());
                let _ = writeln!(out, "<VARIANCE> {dim}");
                vec_line(&mut out, g.var());
                let _ = writeln!(out, "<GCONST> {}", num(g.gconst()));
            }
        }
        let _ = writeln!(out, "<TRANSP> {}", n + 2);
        for i in 0..n + 2 {
            let row = h.trans.row(i);
            if !finite(row) {
                return bad(what(), format!("transition row {i} is not finite"));
            }
            vec_line(&mut out, row);
        }
        out.push_str("<ENDHMM>\n");
    }
    Ok(out)
}

/// Writes all models of a set to an MMF on disk.
pub fn write_mmf_file(path: impl AsRef<Path>, set: &ModelSet, kind: ParmKind) -> Result<()> {
    write_bytes(path.as_ref(), write_mmf_string(set, kind)?.as_bytes())
}
