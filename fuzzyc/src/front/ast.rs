//! The syntax tree: what the text says, with spans, before names are resolved.

use crate::ir::{Hedge, Span, VarKind};

#[derive(Debug, Clone)]
pub(crate) struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Num {
    pub value: f64,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub(crate) enum ValueAst {
    Num(Num),
    Ident(Ident),
}

impl ValueAst {
    pub fn span(&self) -> Span {
        match self {
            ValueAst::Num(n) => n.span,
            ValueAst::Ident(i) => i.span,
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct RangeLit {
    pub min: Num,
    pub max: Num,
    pub span: Span,
}

#[derive(Debug, Default)]
pub(crate) struct File {
    pub blocks: Vec<Block>,
}

#[derive(Debug)]
pub(crate) struct Block {
    pub name: Option<Ident>,
    /// The `FUNCTION_BLOCK name` header.
    pub header: Span,
    pub vars: Vec<VarDecl>,
    pub sections: Vec<Section>,
    pub rule_blocks: Vec<RuleBlockAst>,
    pub options: Vec<OptionBlock>,
    /// Lower-case names whose declaration was skipped as a syntax error (no "undefined" echo).
    pub skipped_names: Vec<String>,
}

#[derive(Debug)]
pub(crate) struct VarDecl {
    pub kind: VarKind,
    pub name: Ident,
    pub range: Option<RangeLit>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SectionKind {
    Fuzzify,
    Defuzzify,
}

#[derive(Debug)]
pub(crate) struct Section {
    pub kind: SectionKind,
    pub var: Ident,
    pub header: Span,
    pub stmts: Vec<Stmt>,
}

#[derive(Debug)]
pub(crate) struct Stmt {
    pub kind: StmtKind,
    pub span: Span,
}

#[derive(Debug)]
pub(crate) enum StmtKind {
    Term(TermDef),
    Range(RangeLit),
    /// `METHOD : name` (`None` for fuzzylite's empty `METHOD :`).
    Method(Option<Ident>),
    Default {
        value: ValueAst,
        /// `| NC` after the value (fuzzylite: lock the previous value).
        or: Option<Ident>,
        /// Written `DEFAULT = v` instead of `:=`.
        plain_eq: bool,
    },
    Accu(Ident),
    Lock(Vec<Ident>),
    Enabled(Ident),
    /// `AND : …` and friends, which belong in a rule block.
    Op(OpKind),
}

#[derive(Debug)]
pub(crate) struct TermDef {
    pub name: Ident,
    pub shape: ShapeAst,
}

#[derive(Debug)]
pub(crate) enum ShapeAst {
    Points(Vec<(ValueAst, ValueAst)>),
    Call { name: Ident, args: Vec<ArgAst> },
    Function { expr: ExprAst },
    Number(Num),
}

#[derive(Debug)]
pub(crate) enum ArgAst {
    Value(ValueAst),
    Point(ValueAst, ValueAst, Span),
}

impl ArgAst {
    pub fn span(&self) -> Span {
        match self {
            ArgAst::Value(v) => v.span(),
            ArgAst::Point(_, _, s) => *s,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BinOpAst {
    Add,
    Sub,
    Mul,
    Div,
    Rem,
    Pow,
}

#[derive(Debug)]
pub(crate) enum ExprAst {
    Num(f64),
    Ident(Ident),
    Neg(Box<ExprAst>),
    Bin(BinOpAst, Box<ExprAst>, Box<ExprAst>),
    Call(Ident, Vec<ExprAst>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum OpKind {
    And,
    Or,
    Act,
    Accu,
}

#[derive(Debug)]
pub(crate) struct RuleBlockAst {
    pub name: Option<Ident>,
    pub header: Span,
    pub items: Vec<RbItem>,
}

#[derive(Debug)]
pub(crate) enum RbItem {
    Op {
        kind: OpKind,
        name: Ident,
        span: Span,
    },
    Enabled {
        value: Ident,
    },
    Rule(RuleAst),
    Table(TableAst),
}

#[derive(Debug)]
pub(crate) struct RuleAst {
    pub number: Option<(String, Span)>,
    pub cond: CondAst,
    pub concl: Vec<ConclAst>,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Conn {
    And,
    Or,
}

#[derive(Debug)]
pub(crate) enum CondAst {
    Is {
        var: Ident,
        hedges: Vec<(Hedge, Span)>,
        term: Ident,
    },
    Not(Box<CondAst>),
    /// Operands joined by connectives, as written (precedence is the dialect's).
    Chain(Vec<CondAst>, Vec<Conn>),
}

#[derive(Debug)]
pub(crate) struct ConclAst {
    pub var: Ident,
    pub hedges: Vec<(Hedge, Span)>,
    pub term: Ident,
    pub weight: Option<Num>,
}

#[derive(Debug)]
pub(crate) struct TableAst {
    pub row_var: Ident,
    pub conn: Conn,
    pub col_var: Ident,
    pub out_var: Ident,
    pub weight: Option<Num>,
    pub columns: Vec<Ident>,
    pub rows: Vec<TableRow>,
}

#[derive(Debug)]
pub(crate) struct TableRow {
    pub term: Ident,
    pub cells: Vec<Ident>,
    pub span: Span,
}

#[derive(Debug)]
pub(crate) struct OptionBlock {
    pub items: Vec<(Ident, ValueAst, Span)>,
}
