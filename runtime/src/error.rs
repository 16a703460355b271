//! The two error types of tandem's process code.
//!
//! - [`FieldError`]: a configuration field that was refused, as *path, value, allowed*. Every
//!   config validator (deployment, controller, gains, plant, relay, device parameters) returns
//!   it, so every refusal names the field and what it may be.
//! - [`Error`]: what a process's set-up or run failed with, a message or a wrapped
//!   [`std::error::Error`], with the context it happened in ([`Context::context`]). `?` converts
//!   the runtime's own errors, `String`s and the standard library's I/O and parse errors into
//!   it; another crate's error type converts with [`Error::new`] (or its own `From` impl).
//!
//! Hand-written rather than `thiserror`: two small types, no derive needed, no new dependency.

use std::borrow::Cow;
use std::error::Error as StdError;
use std::fmt;

/// A refused configuration field: where, what was found, what is allowed.
///
/// Displayed `path = value: allowed` (`path: allowed` when there is no single value, e.g. a
/// missing section or a file that does not parse).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted path of the field, e.g. `device[1].model`, `profile.primary.lambda_per_s`.
    pub path: String,
    /// What was found, as written (empty when there is no single value).
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl FieldError {
    /// A refused field.
    pub fn new(
        path: impl Into<String>,
        value: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            path: path.into(),
            value: value.into(),
            allowed: allowed.into(),
        }
    }

    /// A field refused as a whole, without a single value (missing, unreadable).
    pub fn without_value(path: impl Into<String>, allowed: impl Into<String>) -> Self {
        Self::new(path, "", allowed)
    }

    /// The same error for a field inside `scope` (`jitter.ms` inside `link[0]` →
    /// `link[0].jitter.ms`); an empty scope changes nothing.
    pub fn within(mut self, scope: &str) -> Self {
        if !scope.is_empty() {
            self.path = if self.path.is_empty() {
                scope.to_owned()
            } else {
                format!("{scope}.{}", self.path)
            };
        }
        self
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.value.is_empty() {
            write!(f, "{}: {}", self.path, self.allowed)
        } else {
            write!(f, "{} = {}: {}", self.path, self.value, self.allowed)
        }
    }
}

impl StdError for FieldError {}

/// The interfaces that still carry errors as text (scheme and controller hooks) take a
/// [`FieldError`] with `?`.
impl From<FieldError> for String {
    fn from(e: FieldError) -> Self {
        e.to_string()
    }
}

/// What a process's set-up or run failed with: a message or a wrapped error, and optionally the
/// context it happened in. Displayed `context: cause` (the cause alone without a context).
#[derive(Debug)]
pub struct Error {
    context: Option<Cow<'static, str>>,
    cause: Cause,
}

#[derive(Debug)]
enum Cause {
    Message(String),
    Source(Box<dyn StdError + Send + Sync + 'static>),
}

impl Error {
    /// An error with a message only.
    pub fn msg(message: impl fmt::Display) -> Self {
        Self {
            context: None,
            cause: Cause::Message(message.to_string()),
        }
    }

    /// Wraps any error (kept as [`std::error::Error::source`]).
    pub fn new<E: StdError + Send + Sync + 'static>(e: E) -> Self {
        Self {
            context: None,
            cause: Cause::Source(Box::new(e)),
        }
    }

    /// The same error, said to have happened while doing `context`.
    pub fn context(self, context: impl Into<Cow<'static, str>>) -> Self {
        Self {
            context: Some(context.into()),
            cause: Cause::Source(Box::new(self)),
        }
    }

    /// The wrapped error of type `E`, at any depth of context.
    pub fn find<E: StdError + 'static>(&self) -> Option<&E> {
        let mut e: Option<&(dyn StdError + 'static)> = Some(self);
        while let Some(x) = e {
            if let Some(found) = x.downcast_ref::<E>() {
                return Some(found);
            }
            e = x.source();
        }
        None
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(c) = &self.context {
            write!(f, "{c}: ")?;
        }
        match &self.cause {
            Cause::Message(m) => f.write_str(m),
            Cause::Source(e) => write!(f, "{e}"),
        }
    }
}

impl StdError for Error {
    fn source(&self) -> Option<&(dyn StdError + 'static)> {
        match &self.cause {
            Cause::Message(_) => None,
            Cause::Source(e) => Some(&**e),
        }
    }
}

/// Back to text, for the interfaces that carry errors as `String` (service hooks, schemes).
impl From<Error> for String {
    fn from(e: Error) -> Self {
        e.to_string()
    }
}

impl From<String> for Error {
    fn from(m: String) -> Self {
        Self::msg(m)
    }
}

impl From<&str> for Error {
    fn from(m: &str) -> Self {
        Self::msg(m)
    }
}

/// `From` for the error types of the runtime, its dependencies and the standard library.
macro_rules! wrap {
    ($($t:ty),* $(,)?) => {
        $(impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Self::new(e)
            }
        })*
    };
}

wrap!(
    FieldError,
    crate::ports::PortError,
    crate::rt::RtError,
    crate::lockstep::LockstepError,
    tandem_ipc::names::NameError,
    std::io::Error,
    serde_json::Error,
    toml::de::Error,
    toml::ser::Error,
);

/// Adds context to an error on its way up: `Ports::open(..).context("opening the ports")?`.
pub trait Context<T> {
    /// The error, if any, as an [`Error`] said to have happened while doing `context`.
    fn context(self, context: impl Into<Cow<'static, str>>) -> Result<T, Error>;
}

impl<T, E: Into<Error>> Context<T> for Result<T, E> {
    fn context(self, context: impl Into<Cow<'static, str>>) -> Result<T, Error> {
        self.map_err(|e| e.into().context(context))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_field_error_names_path_value_and_allowed() {
        let e = FieldError::new("device[1].model", "\"omega\"", "one of phantom, pantograph");
        assert_eq!(
            e.to_string(),
            "device[1].model = \"omega\": one of phantom, pantograph"
        );
        let e = FieldError::without_value("profile.primary", "section missing (required here)");
        assert_eq!(
            e.to_string(),
            "profile.primary: section missing (required here)"
        );
    }

    #[test]
    fn within_prefixes_the_scope() {
        let e = FieldError::new("jitter.ms", "-1", "≥ 0").within("link[0]");
        assert_eq!(e.path, "link[0].jitter.ms");
        assert_eq!(e.to_string(), "link[0].jitter.ms = -1: ≥ 0");
        assert_eq!(e.clone().within(""), e);
        assert_eq!(FieldError::new("", "", "x").within("relay").path, "relay");
    }

    #[test]
    fn an_error_keeps_its_cause_and_context() {
        let field = FieldError::new("rate_hz", "0", "> 0");
        let e = Error::from(field.clone()).context("loading d.toml");
        assert_eq!(e.to_string(), "loading d.toml: rate_hz = 0: > 0");
        assert_eq!(e.find::<FieldError>(), Some(&field));
        let e = e.context("tandemd");
        assert_eq!(e.to_string(), "tandemd: loading d.toml: rate_hz = 0: > 0");
        assert_eq!(e.find::<FieldError>(), Some(&field));
        assert!(e.find::<std::io::Error>().is_none());
    }

    #[test]
    fn question_mark_takes_messages_and_std_errors() {
        fn text() -> Result<(), Error> {
            Err("--queue = 0: at least 1".to_string())?
        }
        fn io() -> Result<(), Error> {
            std::fs::read("/nonexistent/tandem").context("reading /nonexistent/tandem")?;
            Ok(())
        }
        assert_eq!(text().unwrap_err().to_string(), "--queue = 0: at least 1");
        assert!(text().unwrap_err().source().is_none());
        let e = io().unwrap_err();
        assert!(
            e.to_string().starts_with("reading /nonexistent/tandem: "),
            "{e}"
        );
        assert!(e.find::<std::io::Error>().is_some());
        // and back to text unchanged, for the String-typed hooks
        let s: String = Error::msg("x = 1: y").into();
        assert_eq!(s, "x = 1: y");
    }
}
