//! A recursive-descent parser of the emitted ST subset.

use crate::ast::*;
use crate::error::{Error, Rule};
use crate::lex::{Spanned, Tok, tokens};

struct Parser<'a> {
    toks: Vec<Spanned>,
    pos: usize,
    place: &'a str,
    /// Strict IEC 61131-3: `;` required after `END_IF` and `END_FOR`.
    strict: bool,
}

type R<T> = Result<T, Error>;

/// A POU's head: kind, name, return type, `EXTENDS` base, `PRIVATE`.
type Head = (PouKind, String, Option<TypeName>, Option<String>, bool);

impl<'a> Parser<'a> {
    fn new(place: &'a str, text: &str) -> R<Self> {
        Ok(Parser {
            toks: tokens(place, text)?,
            pos: 0,
            place,
            strict: false,
        })
    }

    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .or(self.toks.last())
            .map(|t| t.1)
            .unwrap_or(0)
    }

    fn err(&self, m: impl Into<String>) -> Error {
        Error::new(Rule::Syntax, format!("{}:{}", self.place, self.line()), m)
    }

    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }

    fn peek_at(&self, k: usize) -> Option<&Tok> {
        self.toks.get(self.pos + k).map(|t| &t.0)
    }

    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).map(|t| t.0.clone());
        self.pos += 1;
        t
    }

    fn at_kw(&self, k: &str) -> bool {
        matches!(self.peek(), Some(Tok::Kw(w)) if *w == k)
    }

    fn at_sym(&self, s: &str) -> bool {
        matches!(self.peek(), Some(Tok::Sym(w)) if *w == s)
    }

    fn eat_kw(&mut self, k: &str) -> bool {
        let yes = self.at_kw(k);
        if yes {
            self.pos += 1;
        }
        yes
    }

    fn eat_sym(&mut self, s: &str) -> bool {
        let yes = self.at_sym(s);
        if yes {
            self.pos += 1;
        }
        yes
    }

    fn kw(&mut self, k: &str) -> R<()> {
        if self.eat_kw(k) {
            Ok(())
        } else {
            Err(self.err(format!("expected {k}, found {:?}", self.peek())))
        }
    }

    fn sym(&mut self, s: &str) -> R<()> {
        if self.eat_sym(s) {
            Ok(())
        } else {
            Err(self.err(format!("expected `{s}`, found {:?}", self.peek())))
        }
    }

    fn ident(&mut self) -> R<String> {
        match self.next() {
            Some(Tok::Ident(s)) => Ok(s),
            t => {
                self.pos -= 1;
                Err(self.err(format!("expected an identifier, found {t:?}")))
            }
        }
    }

    /// The `;` after a structured statement's `end` keyword: optional in TwinCAT's
    /// dialect, required by the strict profile.
    fn terminator(&mut self, end: &str) -> R<()> {
        if !self.eat_sym(";") && self.strict {
            return Err(Error::new(
                Rule::Terminator,
                format!("{}:{}", self.place, self.line()),
                format!("`{end}` without its `;` (strict IEC 61131-3)"),
            ));
        }
        Ok(())
    }

    fn done(&self) -> bool {
        self.pos >= self.toks.len()
    }

    // ---- declarations ----

    fn type_name(&mut self) -> R<TypeName> {
        if self.eat_kw("ARRAY") {
            self.sym("[")?;
            let mut dims = Vec::new();
            loop {
                let lo = self.expr()?;
                self.sym("..")?;
                let hi = self.expr()?;
                dims.push((lo, hi));
                if !self.eat_sym(",") {
                    break;
                }
            }
            self.sym("]")?;
            self.kw("OF")?;
            let element = self.type_name()?;
            return Ok(TypeName::Array(dims, Box::new(element)));
        }
        Ok(TypeName::Named(self.ident()?))
    }

    fn decls(&mut self, out: &mut Vec<Decl>) -> R<()> {
        while !self.at_kw("END_VAR") && !self.at_kw("END_STRUCT") {
            if self.done() {
                return Err(self.err("unterminated declaration section"));
            }
            let line = self.line();
            let mut names = vec![self.ident()?];
            while self.eat_sym(",") {
                names.push(self.ident()?);
            }
            self.sym(":")?;
            let ty = self.type_name()?;
            let init = if self.eat_sym(":=") {
                if self.eat_sym("[") {
                    let mut list = vec![self.expr()?];
                    while self.eat_sym(",") {
                        list.push(self.expr()?);
                    }
                    self.sym("]")?;
                    Some(Init::List(list))
                } else {
                    Some(Init::Expr(self.expr()?))
                }
            } else {
                None
            };
            self.sym(";")?;
            for name in names {
                out.push(Decl {
                    name,
                    ty: ty.clone(),
                    init: init.clone(),
                    line,
                });
            }
        }
        Ok(())
    }

    fn sections(&mut self, out: &mut Vec<(Section, Decl)>) -> R<()> {
        loop {
            let section = if self.eat_kw("VAR_INPUT") {
                Section::Input
            } else if self.eat_kw("VAR_OUTPUT") {
                Section::Output
            } else if self.eat_kw("VAR_IN_OUT") {
                Section::InOut
            } else if self.eat_kw("VAR_TEMP") {
                Section::Temp
            } else if self.eat_kw("VAR") {
                Section::Local
            } else {
                return Ok(());
            };
            let mut decls = Vec::new();
            self.decls(&mut decls)?;
            self.kw("END_VAR")?;
            out.extend(decls.into_iter().map(|d| (section, d)));
        }
    }

    // ---- expressions ----

    fn expr(&mut self) -> R<Expr> {
        self.binary(0)
    }

    fn binary(&mut self, level: usize) -> R<Expr> {
        // Lowest to highest precedence (IEC 61131-3 table 71).
        const LEVELS: &[&[(&str, BinOp)]] = &[
            &[("OR", BinOp::Or)],
            &[("XOR", BinOp::Xor)],
            &[("AND", BinOp::And), ("&", BinOp::And)],
            &[("=", BinOp::Eq), ("<>", BinOp::Ne)],
            &[
                ("<", BinOp::Lt),
                ("<=", BinOp::Le),
                (">", BinOp::Gt),
                (">=", BinOp::Ge),
            ],
            &[("+", BinOp::Add), ("-", BinOp::Sub)],
            &[("*", BinOp::Mul), ("/", BinOp::Div), ("MOD", BinOp::Mod)],
        ];
        if level == LEVELS.len() {
            return self.unary();
        }
        let mut lhs = self.binary(level + 1)?;
        'outer: loop {
            for (text, op) in LEVELS[level] {
                if self.eat_sym(text) || self.eat_kw(text) {
                    let rhs = self.binary(level + 1)?;
                    lhs = Expr::Bin(*op, Box::new(lhs), Box::new(rhs));
                    continue 'outer;
                }
            }
            return Ok(lhs);
        }
    }

    fn unary(&mut self) -> R<Expr> {
        if self.eat_sym("-") {
            return Ok(Expr::Neg(Box::new(self.unary()?)));
        }
        if self.eat_sym("+") {
            return self.unary();
        }
        if self.eat_kw("NOT") {
            return Ok(Expr::Not(Box::new(self.unary()?)));
        }
        self.primary()
    }

    fn args(&mut self) -> R<Vec<(Option<String>, Expr)>> {
        let mut args = Vec::new();
        if self.eat_sym(")") {
            return Ok(args);
        }
        loop {
            let named = matches!(self.peek(), Some(Tok::Ident(_)))
                && matches!(self.peek_at(1), Some(Tok::Sym(":=")));
            if named {
                let name = self.ident()?;
                self.sym(":=")?;
                args.push((Some(name), self.expr()?));
            } else {
                args.push((None, self.expr()?));
            }
            if !self.eat_sym(",") {
                break;
            }
        }
        self.sym(")")?;
        Ok(args)
    }

    fn path_rest(&mut self, first: String, line: usize) -> R<Path> {
        let mut parts = vec![(first, Vec::new())];
        loop {
            if self.eat_sym("[") {
                let mut idx = vec![self.expr()?];
                while self.eat_sym(",") {
                    idx.push(self.expr()?);
                }
                self.sym("]")?;
                let last = parts.last_mut().ok_or_else(|| self.err("empty path"))?;
                last.1.extend(idx);
            } else if self.at_sym(".") && matches!(self.peek_at(1), Some(Tok::Ident(_))) {
                self.pos += 1;
                let name = self.ident()?;
                parts.push((name, Vec::new()));
            } else {
                return Ok(Path { parts, line });
            }
        }
    }

    fn primary(&mut self) -> R<Expr> {
        let line = self.line();
        match self.next() {
            Some(Tok::Real(v)) => Ok(Expr::Real(v)),
            Some(Tok::Int(v)) => Ok(Expr::Int(v)),
            Some(Tok::Word(v)) => Ok(Expr::Word(v)),
            Some(Tok::Kw("TRUE")) => Ok(Expr::Bool(true)),
            Some(Tok::Kw("FALSE")) => Ok(Expr::Bool(false)),
            Some(Tok::Str(text)) => Ok(Expr::Str(text)),
            Some(Tok::Sym("(")) => {
                let e = self.expr()?;
                self.sym(")")?;
                Ok(e)
            }
            Some(Tok::Ident(name)) => {
                if self.eat_sym("#") {
                    // A typed literal: LREAL#1.0 is a real, anything else (REAL#…) is not.
                    let upper = name.to_ascii_uppercase();
                    if upper != "LREAL" {
                        return Err(Error::new(
                            Rule::Type,
                            format!("{}:{line}", self.place),
                            format!("typed literal `{name}#…`: only LREAL is allowed"),
                        ));
                    }
                    let neg = self.eat_sym("-");
                    return match self.next() {
                        Some(Tok::Real(v)) => Ok(Expr::Real(if neg { -v } else { v })),
                        _ => Err(self.err("expected a real after LREAL#")),
                    };
                }
                if self.eat_sym("(") {
                    let args = self.args()?;
                    return Ok(Expr::Call(name, args, line));
                }
                Ok(Expr::Path(self.path_rest(name, line)?))
            }
            t => {
                self.pos -= 1;
                Err(self.err(format!("expected an expression, found {t:?}")))
            }
        }
    }

    // ---- statements ----

    fn stmts(&mut self, ends: &[&str]) -> R<Vec<Stmt>> {
        let mut out = Vec::new();
        while !ends.iter().any(|e| self.at_kw(e)) {
            if self.done() {
                if ends.is_empty() {
                    break;
                }
                return Err(self.err(format!("expected one of {ends:?}")));
            }
            if self.eat_sym(";") {
                continue;
            }
            out.push(self.stmt()?);
        }
        Ok(out)
    }

    fn stmt(&mut self) -> R<Stmt> {
        let line = self.line();
        if self.eat_kw("IF") {
            let mut arms = Vec::new();
            let cond = self.expr()?;
            self.kw("THEN")?;
            arms.push((cond, self.stmts(&["ELSIF", "ELSE", "END_IF"])?));
            let mut otherwise = Vec::new();
            loop {
                if self.eat_kw("ELSIF") {
                    let cond = self.expr()?;
                    self.kw("THEN")?;
                    arms.push((cond, self.stmts(&["ELSIF", "ELSE", "END_IF"])?));
                } else if self.eat_kw("ELSE") {
                    otherwise = self.stmts(&["END_IF"])?;
                } else {
                    self.kw("END_IF")?;
                    break;
                }
            }
            self.terminator("END_IF")?;
            return Ok(Stmt::If(arms, otherwise));
        }
        if self.eat_kw("FOR") {
            let name = self.ident()?;
            let var = Path {
                parts: vec![(name, Vec::new())],
                line,
            };
            self.sym(":=")?;
            let from = self.expr()?;
            self.kw("TO")?;
            let to = self.expr()?;
            let by = if self.eat_kw("BY") {
                Some(self.expr()?)
            } else {
                None
            };
            self.kw("DO")?;
            let body = self.stmts(&["END_FOR"])?;
            self.kw("END_FOR")?;
            self.terminator("END_FOR")?;
            return Ok(Stmt::For {
                var,
                from,
                to,
                by,
                body,
            });
        }
        if self.eat_kw("RETURN") {
            self.sym(";")?;
            return Ok(Stmt::Return);
        }
        if self.eat_kw("EXIT") {
            self.sym(";")?;
            return Ok(Stmt::Exit);
        }
        let first = self.ident()?;
        let target = self.path_rest(first, line)?;
        if self.eat_sym(":=") {
            let value = self.expr()?;
            self.sym(";")?;
            return Ok(Stmt::Assign(target, value));
        }
        if self.eat_sym("(") {
            let mut inputs = Vec::new();
            let mut outputs = Vec::new();
            let mut positional = Vec::new();
            if !self.eat_sym(")") {
                loop {
                    let named = matches!(self.peek(), Some(Tok::Ident(_)))
                        && matches!(self.peek_at(1), Some(Tok::Sym(":=")) | Some(Tok::Sym("=>")));
                    if !named {
                        positional.push(self.expr()?);
                        if !self.eat_sym(",") {
                            break;
                        }
                        continue;
                    }
                    let name = self.ident()?;
                    if self.eat_sym(":=") {
                        inputs.push((name, self.expr()?));
                    } else if self.eat_sym("=>") {
                        let first = self.ident()?;
                        let line = self.line();
                        outputs.push((name, self.path_rest(first, line)?));
                    } else {
                        return Err(self.err("expected `:=` or `=>` in a call"));
                    }
                    if !self.eat_sym(",") {
                        break;
                    }
                }
                self.sym(")")?;
            }
            self.sym(";")?;
            return Ok(Stmt::Call {
                target,
                inputs,
                outputs,
                positional,
            });
        }
        Err(self.err("expected `:=` or a call"))
    }

    // ---- units ----

    fn pou_head(&mut self) -> R<Head> {
        let kind = if self.eat_kw("FUNCTION_BLOCK") {
            PouKind::FunctionBlock
        } else if self.eat_kw("FUNCTION") {
            PouKind::Function
        } else if self.eat_kw("METHOD") {
            PouKind::Method
        } else {
            return Err(self.err("expected FUNCTION, FUNCTION_BLOCK or METHOD"));
        };
        // A method's access specifier.
        let mut private = false;
        if kind == PouKind::Method
            && matches!(self.peek_at(1), Some(Tok::Ident(_)))
            && let Some(Tok::Ident(w)) = self.peek()
        {
            match w.to_ascii_uppercase().as_str() {
                "PRIVATE" => private = true,
                "PUBLIC" => {}
                other => {
                    return Err(self.err(format!("access specifier {other} is outside the subset")));
                }
            }
            self.pos += 1;
        }
        let name = self.ident()?;
        let mut extends = None;
        if matches!(self.peek(), Some(Tok::Ident(w)) if w.eq_ignore_ascii_case("EXTENDS")) {
            self.pos += 1;
            let mut base = self.ident()?;
            while self.eat_sym(".") {
                base = format!("{base}.{}", self.ident()?);
            }
            extends = Some(base);
        }
        let ret = if self.eat_sym(":") {
            Some(self.type_name()?)
        } else {
            None
        };
        if kind == PouKind::Function && ret.is_none() {
            return Err(self.err("a FUNCTION needs a return type"));
        }
        Ok((kind, name, ret, extends, private))
    }
}

/// Parses a POU from its declaration and implementation texts (`place` names it).
pub fn pou(place: &str, declaration: &str, implementation: &str) -> Result<Pou, Error> {
    pou_in(place, declaration, implementation, false)
}

/// [`pou`], in the strict profile when `strict` (a `;` after every `END_IF`/`END_FOR`).
pub fn pou_in(
    place: &str,
    declaration: &str,
    implementation: &str,
    strict: bool,
) -> Result<Pou, Error> {
    let mut p = Parser::new(place, declaration)?;
    let (kind, name, ret, extends, private) = p.pou_head()?;
    let mut decls = Vec::new();
    p.sections(&mut decls)?;
    for end in ["END_FUNCTION", "END_FUNCTION_BLOCK", "END_METHOD"] {
        p.eat_kw(end);
    }
    if !p.done() {
        return Err(p.err("unexpected text after the declarations"));
    }
    let mut b = Parser::new(place, implementation)?;
    b.strict = strict;
    let body = b.stmts(&[])?;
    Ok(Pou {
        kind,
        name,
        ret,
        extends,
        decls,
        body,
        methods: Vec::new(),
        private,
    })
}

/// Parses a global variable list declaration.
pub fn gvl(place: &str, name: &str, declaration: &str) -> Result<Gvl, Error> {
    let mut p = Parser::new(place, declaration)?;
    p.kw("VAR_GLOBAL")?;
    let constant = p.eat_kw("CONSTANT");
    let mut decls = Vec::new();
    p.decls(&mut decls)?;
    p.kw("END_VAR")?;
    if !p.done() {
        return Err(p.err("unexpected text after END_VAR"));
    }
    Ok(Gvl {
        name: name.to_string(),
        constant,
        decls,
    })
}

/// Parses a `TYPE name : STRUCT … END_STRUCT END_TYPE` declaration.
pub fn structure(place: &str, declaration: &str) -> Result<Struct, Error> {
    match dut(place, declaration)? {
        Dut::Struct(s) => Ok(s),
        _ => Err(Error::new(Rule::Syntax, place, "not a STRUCT")),
    }
}

/// Parses a DUT declaration: `TYPE name :` then `STRUCT … END_STRUCT`, `UNION …
/// END_UNION`, `(A := 0, …) [base];` (an ENUM) or `<type>;` (an alias), then `END_TYPE`.
pub fn dut(place: &str, declaration: &str) -> Result<Dut, Error> {
    let mut p = Parser::new(place, declaration)?;
    p.kw("TYPE")?;
    let name = p.ident()?;
    p.sym(":")?;
    let dut = if p.eat_kw("STRUCT") {
        let mut members = Vec::new();
        p.decls(&mut members)?;
        p.kw("END_STRUCT")?;
        Dut::Struct(Struct { name, members })
    } else if p.eat_kw("UNION") {
        let mut members = Vec::new();
        while !p.at_kw("END_UNION") {
            if p.done() {
                return Err(p.err("unterminated UNION"));
            }
            let line = p.line();
            let member = p.ident()?;
            p.sym(":")?;
            let ty = p.type_name()?;
            p.sym(";")?;
            members.push(Decl {
                name: member,
                ty,
                init: None,
                line,
            });
        }
        p.kw("END_UNION")?;
        Dut::Union(name, members)
    } else if p.eat_sym("(") {
        let mut members = Vec::new();
        loop {
            let member = p.ident()?;
            p.sym(":=")?;
            let value = match p.next() {
                Some(Tok::Int(v)) => v,
                t => return Err(p.err(format!("expected an integer value, found {t:?}"))),
            };
            members.push((member, value));
            if !p.eat_sym(",") {
                break;
            }
        }
        p.sym(")")?;
        if matches!(p.peek(), Some(Tok::Ident(_))) {
            let base = p.ident()?;
            if !base.eq_ignore_ascii_case("INT") {
                return Err(p.err(format!("ENUM base type {base}: only INT is in the subset")));
            }
        }
        p.sym(";")?;
        Dut::Enum(name, members)
    } else {
        let ty = p.type_name()?;
        p.sym(";")?;
        Dut::Alias(name, ty)
    };
    p.kw("END_TYPE")?;
    p.eat_sym(";");
    if !p.done() {
        return Err(p.err("unexpected text after END_TYPE"));
    }
    Ok(dut)
}
