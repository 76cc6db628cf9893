//! # stinterp
//!
//! A test-only interpreter for the Structured Text that taut emits for TwinCAT
//! (`generated/st/<module>/`), so that the project can prove — without a PLC or an ST
//! compiler — that the ST computes bit for bit what the generated Rust computes.
//!
//! It reads the **emitted text**: the CDATA sections of `.TcPOU`/`.TcGVL` files
//! ([`xml::tc_object`]), and enforces TwinCAT's rules as a gate:
//!
//! - statically ([`Sources::check`]): identifiers against the IEC/TwinCAT keyword list
//!   (case-insensitive) and the 31-character limit; `REAL` and every type outside the
//!   subset (below); `**` and `EXPT`; `SEL`; integer
//!   literals where reals are expected and real literals without digits around the point;
//!   constant indices outside the declared bounds; and every division by anything but a
//!   non-zero literal outside the `THEN` branch of `IF <divisor> <> 0.0`;
//! - at run time: indices out of bounds, division by zero, `SQRT` of a negative number,
//!   `LN` of a non-positive one, and NaN made of non-NaN operands (an invalid operation)
//!   are errors, as TwinCAT's floating-point exceptions would stop the task.
//!
//! - in the **strict** profile ([`Sources::strict`], what [`load_dir`] uses): a `;` after
//!   every `END_IF`/`END_FOR` ([`Rule::Terminator`]), named types only in interfaces
//!   ([`Rule::AnonymousType`]), no name of a block equal to a GVL's ignoring case
//!   ([`Rule::GlobalClash`]); `METHOD PRIVATE` is callable from its own block only.
//!
//! The subset's types: LREAL, BOOL, INT, LWORD (`16#…` literals, `AND`/`OR`/`XOR`), arrays
//! of LREAL (anonymous or named in a `.TcDUT`) and anonymous arrays of INT and BOOL,
//! ENUMs (`E.Member`, an INT does not fit), UNIONs of 64-bit members (one storage, each
//! member a view of its bits) and function blocks; the statements `:=`, `IF`, `FOR` (with
//! `EXIT`), `RETURN` and calls. The interpreter counts every comparison of an LREAL NaN
//! ([`Program::nan_comparisons`]: ordered ones would raise invalid-operation on a PLC)
//! and every LREAL operation ([`Program::operations`], for cycle costs).
//!
//! Execution follows IEC semantics on IEEE binary64: `+ − * /` are Rust's `f64`
//! operators, `SQRT`, `SIN`, `COS`, `EXP`, `LN` are libm's (as taut-core's, so the results
//! can equal the generated Rust bit for bit), `ABS` clears the sign bit; function-block
//! instances keep their variables between calls (`VAR_TEMP` is reset every call) and
//! METHODs run on the instance.
//!
//! Entry point: [`load_dir`] (or [`Sources::add_file`] + [`Sources::check`]), then
//! [`Program::instance`] and [`Instance::call`].

pub mod ast;
pub mod error;
pub mod interp;
pub mod keywords;
pub mod lex;
pub mod parse;
pub mod xml;

use std::path::Path;

pub use error::{Error, Rule};
pub use interp::{Instance, Program, Sources};

impl Sources {
    /// No sources yet (TwinCAT's tolerant dialect).
    pub fn new() -> Sources {
        Sources::default()
    }

    /// No sources yet, checked in the strict IEC 61131-3 profile: a `;` after every
    /// `END_IF`/`END_FOR` ([`Rule::Terminator`]), named types only in interfaces
    /// ([`Rule::AnonymousType`]), and no name in a block equal to a GVL's, ignoring case
    /// ([`Rule::GlobalClash`]).
    pub fn strict() -> Sources {
        Sources {
            strict: true,
            ..Sources::default()
        }
    }

    /// Adds the POU or GVL of a `.TcPOU`/`.TcGVL` file's text (`file` names it in errors).
    /// `.TcDUT` files declare named array types, ENUMs, UNIONs and structs.
    pub fn add_file(&mut self, file: &str, text: &str) -> Result<(), Error> {
        let object = xml::tc_object(file, text)?;
        match object.kind.as_str() {
            "POU" => {
                let mut pou = parse::pou_in(
                    file,
                    &object.declaration,
                    &object.implementation,
                    self.strict,
                )?;
                for m in &object.methods {
                    let place = format!("{file}.{}", m.name);
                    let method =
                        parse::pou_in(&place, &m.declaration, &m.implementation, self.strict)?;
                    if method.kind != ast::PouKind::Method {
                        return Err(Error::new(
                            Rule::Syntax,
                            place,
                            "a <Method> must declare a METHOD",
                        ));
                    }
                    pou.methods.push(method);
                }
                if pou.kind == ast::PouKind::Method {
                    return Err(Error::new(
                        Rule::Syntax,
                        file,
                        "a METHOD outside a function block",
                    ));
                }
                self.pous.push((file.to_string(), pou));
            }
            "GVL" => {
                let gvl = parse::gvl(file, &object.name, &object.declaration)?;
                if !gvl.constant {
                    return Err(Error::new(
                        Rule::Type,
                        file,
                        "only VAR_GLOBAL CONSTANT is in the subset",
                    ));
                }
                self.gvls.push((file.to_string(), gvl));
            }
            _ => {
                let dut = parse::dut(file, &object.declaration)?;
                if dut.name() != object.name {
                    return Err(Error::new(
                        Rule::Name,
                        file,
                        format!("the DUT {} declares {}", object.name, dut.name()),
                    ));
                }
                self.duts.push((file.to_string(), dut));
            }
        }
        Ok(())
    }

    /// Adds a POU given as plain declaration and implementation texts (for tests).
    pub fn add_pou(
        &mut self,
        name: &str,
        declaration: &str,
        implementation: &str,
    ) -> Result<(), Error> {
        let pou = parse::pou_in(name, declaration, implementation, self.strict)?;
        self.pous.push((name.to_string(), pou));
        Ok(())
    }

    /// Adds a GVL given as its declaration text (for tests).
    pub fn add_gvl(&mut self, name: &str, declaration: &str) -> Result<(), Error> {
        let gvl = parse::gvl(name, name, declaration)?;
        self.gvls.push((name.to_string(), gvl));
        Ok(())
    }

    /// Adds a DUT given as its declaration text (for tests).
    pub fn add_dut(&mut self, name: &str, declaration: &str) -> Result<(), Error> {
        let dut = parse::dut(name, declaration)?;
        self.duts.push((name.to_string(), dut));
        Ok(())
    }
}

/// Loads and checks every `.TcPOU`, `.TcGVL` and `.TcDUT` file of `dir` in the strict
/// profile ([`Sources::strict`]).
pub fn load_dir(dir: &Path) -> Result<Program, Error> {
    load_dir_in(dir, true)
}

/// [`load_dir`], strict or in TwinCAT's tolerant dialect.
pub fn load_dir_in(dir: &Path, strict: bool) -> Result<Program, Error> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| Error::new(Rule::Syntax, dir.display().to_string(), e.to_string()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e == "TcPOU" || e == "TcGVL" || e == "TcDUT")
        })
        .collect();
    entries.sort();
    let mut sources = if strict {
        Sources::strict()
    } else {
        Sources::new()
    };
    for path in entries {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Error::new(Rule::Syntax, &name, e.to_string()))?;
        sources.add_file(&name, &text)?;
    }
    sources.check()
}
