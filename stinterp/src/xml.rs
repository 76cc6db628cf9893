//! The ST out of TwinCAT's XML files: the `<Declaration>` and `<Implementation><ST>`
//! CDATA sections of a `.TcPOU` (and of its `<Method>`s), `.TcGVL` or `.TcDUT`, and the
//! `<ST><xhtml>` bodies of a PLCopen file.

use crate::error::{Error, Rule};

/// One object of a TwinCAT file: its declaration and implementation texts, and its
/// methods (name, declaration, implementation).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TcObject {
    /// `POU`, `GVL` or `DUT`.
    pub kind: String,
    /// The `Name` attribute.
    pub name: String,
    /// The declaration text.
    pub declaration: String,
    /// The implementation (ST) text; empty for GVLs and DUTs.
    pub implementation: String,
    /// The methods, in file order.
    pub methods: Vec<TcObject>,
}

fn cdata_after(text: &str, tag: &str) -> Option<(String, usize)> {
    let start = text.find(&format!("<{tag}>"))?;
    let open = text[start..].find("<![CDATA[")? + start + "<![CDATA[".len();
    let close = text[open..].find("]]>")? + open;
    Some((text[open..close].to_string(), close + 3))
}

fn attribute(tag_text: &str, name: &str) -> Option<String> {
    let key = format!("{name}=\"");
    let start = tag_text.find(&key)? + key.len();
    let end = tag_text[start..].find('"')? + start;
    Some(tag_text[start..end].to_string())
}

/// Parses the text of a `.TcPOU`, `.TcGVL` or `.TcDUT` file (`file` names it in errors).
pub fn tc_object(file: &str, text: &str) -> Result<TcObject, Error> {
    let bad = |m: &str| Error::new(Rule::Syntax, file, m);
    let (kind, open) = ["POU", "GVL", "DUT"]
        .iter()
        .find_map(|k| text.find(&format!("<{k} ")).map(|i| (k.to_string(), i)))
        .ok_or_else(|| bad("no <POU>, <GVL> or <DUT> element"))?;
    let tag_end = text[open..].find('>').ok_or_else(|| bad("unclosed tag"))? + open;
    let name = attribute(&text[open..tag_end], "Name").ok_or_else(|| bad("no Name"))?;
    // The object's own part ends where its first method starts.
    let first_method = text.find("<Method ").unwrap_or(text.len());
    let own = &text[..first_method];
    let (declaration, _) =
        cdata_after(own, "Declaration").ok_or_else(|| bad("no <Declaration> CDATA"))?;
    let implementation = if kind == "POU" {
        cdata_after(own, "ST")
            .ok_or_else(|| bad("no <ST> CDATA"))?
            .0
    } else {
        String::new()
    };
    let mut methods = Vec::new();
    let mut rest = &text[first_method..];
    while let Some(i) = rest.find("<Method ") {
        let tag_end = rest[i..]
            .find('>')
            .ok_or_else(|| bad("unclosed <Method>"))?
            + i;
        let mname =
            attribute(&rest[i..tag_end], "Name").ok_or_else(|| bad("method without Name"))?;
        let end = rest[i..]
            .find("</Method>")
            .ok_or_else(|| bad("unclosed <Method>"))?
            + i;
        let body = &rest[i..end];
        let (mdecl, _) =
            cdata_after(body, "Declaration").ok_or_else(|| bad("method without declaration"))?;
        let (mimpl, _) = cdata_after(body, "ST").ok_or_else(|| bad("method without ST"))?;
        methods.push(TcObject {
            kind: "METHOD".into(),
            name: mname,
            declaration: mdecl,
            implementation: mimpl,
            methods: Vec::new(),
        });
        rest = &rest[end..];
    }
    Ok(TcObject {
        kind,
        name,
        declaration,
        implementation,
        methods,
    })
}

/// XML text unescaped (`&lt;`, `&gt;`, `&quot;`, `&apos;`, `&amp;`).
pub fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// The ST bodies of a PLCopen TC6 file: (POU name, body) for each `<pou>`, and
/// ("POU.Method", body) for each method, in file order.
pub fn plcopen_bodies(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut pou = String::new();
    let mut rest = text;
    loop {
        let next_pou = rest.find("<pou name=\"");
        let next_method = rest.find("<Method name=\"");
        let next_body = rest.find("<ST>");
        let first = [next_pou, next_method, next_body]
            .into_iter()
            .flatten()
            .min();
        let Some(i) = first else { break };
        if Some(i) == next_pou || Some(i) == next_method {
            let start = rest[i..].find('"').map(|k| k + i + 1).unwrap_or(i);
            let end = rest[start..].find('"').map(|k| k + start).unwrap_or(start);
            let name = rest[start..end].to_string();
            if Some(i) == next_pou {
                pou = name;
            } else {
                pou = format!("{}.{name}", pou.split('.').next().unwrap_or(""));
            }
            rest = &rest[end..];
        } else {
            let open = rest[i..].find("<xhtml").map(|k| k + i).unwrap_or(i);
            let content = rest[open..].find('>').map(|k| k + open + 1).unwrap_or(open);
            let close = rest[content..]
                .find("</xhtml>")
                .map(|k| k + content)
                .unwrap_or(content);
            out.push((pou.clone(), unescape(&rest[content..close])));
            rest = &rest[close..];
        }
    }
    out
}
