//! A parser for the `.msg` / `.srv` interface text, enough for type hashing,
//! schema dependency lists and the descriptor checks.
//!
//! Follows the rules of `rosidl_adapter`: `#` starts a comment, a line is
//! `TYPE NAME [DEFAULT]` (a field) or `TYPE NAME=VALUE` (a constant), and a
//! `.srv` is a request and a response separated by a line `---`.

use std::fmt;

/// Primitive type names a `.msg` file may use.
pub const PRIMITIVE_TYPES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// Base (element) type of a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseType {
    /// A primitive from [`PRIMITIVE_TYPES`], unbounded if a string.
    Primitive(String),
    /// `string<=N` (`wide == false`) or `wstring<=N`.
    BoundedString {
        /// `wstring` rather than `string`.
        wide: bool,
        /// Maximum length.
        max: u64,
    },
    /// A nested message `package/msg/name`.
    Nested {
        /// Package of the nested type.
        package: String,
        /// Its name.
        name: String,
    },
}

impl BaseType {
    /// The full name of a nested type (`std_msgs/msg/Header`), else `None`.
    pub fn nested_type_name(&self) -> Option<String> {
        match self {
            BaseType::Nested { package, name } => Some(format!("{package}/msg/{name}")),
            _ => None,
        }
    }
}

/// Array-ness of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArrayKind {
    /// A single value.
    Single,
    /// `T[N]`.
    Fixed(u64),
    /// `T[<=N]`.
    Bounded(u64),
    /// `T[]`.
    Unbounded,
}

/// A field type: base type and array-ness.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MsgType {
    /// Element type.
    pub base: BaseType,
    /// Array-ness.
    pub array: ArrayKind,
    /// The base type as written in the file (`std_msgs/Header`, `KeyValue`).
    pub written: String,
}

impl fmt::Display for MsgType {
    /// Normalised spelling: nested types as `pkg/msg/Type`, then the array
    /// suffix as written (`[]`, `[N]`, `[<=N]`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.base {
            BaseType::Primitive(p) => f.write_str(p)?,
            BaseType::BoundedString { wide, max } => {
                write!(f, "{}string<={max}", if *wide { "w" } else { "" })?
            }
            BaseType::Nested { package, name } => write!(f, "{package}/msg/{name}")?,
        }
        match self.array {
            ArrayKind::Single => Ok(()),
            ArrayKind::Fixed(n) => write!(f, "[{n}]"),
            ArrayKind::Bounded(n) => write!(f, "[<={n}]"),
            ArrayKind::Unbounded => f.write_str("[]"),
        }
    }
}

/// One field of a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MsgField {
    /// Field name.
    pub name: String,
    /// Field type.
    pub ty: MsgType,
    /// Default value text, if any (not part of the type hash).
    pub default: Option<String>,
}

/// One constant of a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MsgConstant {
    /// Constant name.
    pub name: String,
    /// Its type as written (a primitive).
    pub ty: String,
    /// Its value text.
    pub value: String,
}

/// A parsed message: fields in order and constants.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MsgSpec {
    /// Fields, in file order.
    pub fields: Vec<MsgField>,
    /// Constants, in file order.
    pub constants: Vec<MsgConstant>,
}

/// A syntax error in an interface definition.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct ParseError {
    /// 1-based line number in the text parsed.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

fn err(line: usize, message: impl Into<String>) -> ParseError {
    ParseError {
        line,
        message: message.into(),
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Why a field's type string does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TypeSyntaxError {
    /// `T[` without its `]`.
    #[error("unterminated array bracket in `{0}`")]
    UnterminatedArray(String),
    /// An array size or bound that is not a number.
    #[error("bad array size `{size}` in `{text}`")]
    ArraySize {
        /// The size as written.
        size: String,
        /// The whole type string.
        text: String,
    },
    /// `<=N` on a type other than `string` / `wstring`.
    #[error("only strings can be bounded, not `{0}`")]
    BoundedNonString(String),
    /// A string bound that is not a number.
    #[error("bad string bound `{bound}` in `{text}`")]
    StringBound {
        /// The bound as written.
        bound: String,
        /// The whole type string.
        text: String,
    },
    /// Not `[pkg/[msg/]]Name` with identifiers.
    #[error("bad type name `{0}`")]
    TypeName(String),
}

/// Parses a type string such as `float64`, `string<=8`, `std_msgs/Header`,
/// `KeyValue[]` or `char[16]`; `package` resolves names without a package.
pub fn parse_type(package: &str, text: &str) -> Result<MsgType, TypeSyntaxError> {
    let (base_text, array) = match text.find('[') {
        None => (text, ArrayKind::Single),
        Some(open) => {
            let inner = text[open + 1..]
                .strip_suffix(']')
                .ok_or_else(|| TypeSyntaxError::UnterminatedArray(text.to_owned()))?;
            let number = |s: &str| {
                s.parse::<u64>().map_err(|_| TypeSyntaxError::ArraySize {
                    size: s.to_owned(),
                    text: text.to_owned(),
                })
            };
            let array = if inner.is_empty() {
                ArrayKind::Unbounded
            } else if let Some(bound) = inner.strip_prefix("<=") {
                ArrayKind::Bounded(number(bound)?)
            } else {
                ArrayKind::Fixed(number(inner)?)
            };
            (&text[..open], array)
        }
    };
    let base = if let Some((kind, bound)) = base_text.split_once("<=") {
        let wide = match kind {
            "string" => false,
            "wstring" => true,
            _ => return Err(TypeSyntaxError::BoundedNonString(kind.to_owned())),
        };
        let max = bound
            .parse::<u64>()
            .map_err(|_| TypeSyntaxError::StringBound {
                bound: bound.to_owned(),
                text: text.to_owned(),
            })?;
        BaseType::BoundedString { wide, max }
    } else if PRIMITIVE_TYPES.contains(&base_text) {
        BaseType::Primitive(base_text.to_owned())
    } else {
        let parts: Vec<&str> = base_text.split('/').collect();
        let (pkg, name) = match parts.as_slice() {
            ["Header"] => ("std_msgs", "Header"),
            [name] => (package, *name),
            [pkg, name] | [pkg, "msg", name] => (*pkg, *name),
            _ => return Err(TypeSyntaxError::TypeName(base_text.to_owned())),
        };
        if !is_identifier(pkg) || !is_identifier(name) {
            return Err(TypeSyntaxError::TypeName(base_text.to_owned()));
        }
        BaseType::Nested {
            package: pkg.to_owned(),
            name: name.to_owned(),
        }
    };
    Ok(MsgType {
        base,
        array,
        written: base_text.to_owned(),
    })
}

/// Parses the text of one message (or one half of a service) of `package`.
pub fn parse_msg(package: &str, text: &str) -> Result<MsgSpec, ParseError> {
    let mut spec = MsgSpec::default();
    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let (type_text, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| err(line_no, format!("`{line}` has a type but no name")))?;
        let rest = rest.trim_start();
        let ty = parse_type(package, type_text).map_err(|m| err(line_no, m.to_string()))?;
        if let Some((name, value)) = rest.split_once('=') {
            let name = name.trim_end();
            if !is_identifier(name) {
                return Err(err(line_no, format!("bad constant name `{name}`")));
            }
            if !matches!(ty.base, BaseType::Primitive(_)) || ty.array != ArrayKind::Single {
                return Err(err(line_no, "constants must be of a primitive type"));
            }
            spec.constants.push(MsgConstant {
                name: name.to_owned(),
                ty: type_text.to_owned(),
                value: value.trim().to_owned(),
            });
        } else {
            let (name, default) = match rest.split_once(char::is_whitespace) {
                Some((name, default)) => (name, Some(default.trim().to_owned())),
                None => (rest, None),
            };
            if !is_identifier(name) {
                return Err(err(line_no, format!("bad field name `{name}`")));
            }
            if spec.fields.iter().any(|f| f.name == name) {
                return Err(err(line_no, format!("duplicate field `{name}`")));
            }
            spec.fields.push(MsgField {
                name: name.to_owned(),
                ty,
                default,
            });
        }
    }
    Ok(spec)
}

/// The field rosidl puts into a structure that has none.
pub fn placeholder_field() -> MsgField {
    MsgField {
        name: "structure_needs_at_least_one_member".to_owned(),
        ty: MsgType {
            base: BaseType::Primitive("uint8".to_owned()),
            array: ArrayKind::Single,
            written: "uint8".to_owned(),
        },
        default: None,
    }
}

/// Splits a `.srv` text at its `---` line into request and response text.
pub fn split_srv(text: &str) -> Result<(&str, &str), ParseError> {
    let mut offset = 0;
    for (index, line) in text.split_inclusive('\n').enumerate() {
        if line.trim_end() == "---" {
            let request = &text[..offset];
            let response = &text[offset + line.len()..];
            if response.lines().any(|l| l.trim_end() == "---") {
                return Err(err(index + 1, "more than one `---` separator"));
            }
            return Ok((request, response));
        }
        offset += line.len();
    }
    Err(err(
        text.lines().count().max(1),
        "no `---` between request and response",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_fields_constants_and_comments() {
        let text = "# top\nuint8 A = 3 # c\nbyte B=1\nstd_msgs/Header header # h\n\
                    KeyValue[] values\nchar[16] gid\nstring<=8[<=2] s\nfloat64 x 1.5\n";
        let spec = parse_msg("diagnostic_msgs", text).unwrap();
        assert_eq!(spec.constants.len(), 2);
        assert_eq!(spec.constants[0].name, "A");
        assert_eq!(spec.constants[0].value, "3");
        assert_eq!(spec.constants[1].ty, "byte");
        let types: Vec<String> = spec.fields.iter().map(|f| f.ty.to_string()).collect();
        assert_eq!(
            types,
            [
                "std_msgs/msg/Header",
                "diagnostic_msgs/msg/KeyValue[]",
                "char[16]",
                "string<=8[<=2]",
                "float64"
            ]
        );
        assert_eq!(spec.fields[4].default.as_deref(), Some("1.5"));
    }

    #[test]
    fn rejects_bad_lines() {
        assert_eq!(parse_msg("p", "float64\n").unwrap_err().line, 1);
        assert_eq!(parse_msg("p", "\nfloat64 1x\n").unwrap_err().line, 2);
        assert!(parse_msg("p", "int8<=3 x\n").is_err());
        assert!(parse_msg("p", "int8[x] x\n").is_err());
        assert!(parse_msg("p", "a/b/c/d x\n").is_err());
        assert!(parse_msg("p", "int8 x\nint8 x\n").is_err());
    }

    #[test]
    fn type_syntax_errors_say_which() {
        use TypeSyntaxError as E;
        assert_eq!(
            parse_type("p", "int8[3"),
            Err(E::UnterminatedArray("int8[3".into()))
        );
        assert_eq!(
            parse_type("p", "int8[<=x]"),
            Err(E::ArraySize {
                size: "x".into(),
                text: "int8[<=x]".into()
            })
        );
        assert_eq!(
            parse_type("p", "int8<=3"),
            Err(E::BoundedNonString("int8".into()))
        );
        assert_eq!(
            parse_type("p", "string<=n"),
            Err(E::StringBound {
                bound: "n".into(),
                text: "string<=n".into()
            })
        );
        assert_eq!(
            parse_type("p", "a/b/c/d"),
            Err(E::TypeName("a/b/c/d".into()))
        );
        let e = parse_msg("p", "int8 ok\nint8<=3 x\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert_eq!(e.message, "only strings can be bounded, not `int8`");
    }

    #[test]
    fn splits_services() {
        let (req, resp) = split_srv("int8 a\n---\nbool ok\n").unwrap();
        assert_eq!((req, resp), ("int8 a\n", "bool ok\n"));
        let (req, resp) = split_srv("---\nbool ok\n").unwrap();
        assert_eq!((req, resp), ("", "bool ok\n"));
        assert!(split_srv("int8 a\n").is_err());
        assert!(split_srv("---\n---\n").is_err());
    }
}
