//! A small anyhow-like error: a message with the chain of causes that led
//! to it, printed as `error: ...` / `  caused by: ...`.

use std::fmt;

/// An error with context; `chain[0]` is the outermost message.
pub struct Error {
    chain: Vec<String>,
}

impl Error {
    pub fn msg(message: impl fmt::Display) -> Error {
        Error {
            chain: vec![message.to_string()],
        }
    }

    fn wrap(mut self, context: impl fmt::Display) -> Error {
        self.chain.insert(0, context.to_string());
        self
    }

    /// The messages, outermost first.
    #[cfg(test)]
    pub fn chain(&self) -> &[String] {
        &self.chain
    }
}

// No `impl std::error::Error for Error`: that keeps this blanket conversion
// coherent, so `?` works on any standard error.
impl<E: std::error::Error> From<E> for Error {
    fn from(e: E) -> Error {
        let mut chain = vec![e.to_string()];
        let mut source = e.source();
        while let Some(s) = source {
            let s_text = s.to_string();
            if chain.last() != Some(&s_text) {
                chain.push(s_text);
            }
            source = s.source();
        }
        Error { chain }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut it = self.chain.iter();
        if let Some(first) = it.next() {
            write!(f, "error: {first}")?;
        }
        for cause in it {
            write!(f, "\n  caused by: {cause}")?;
        }
        Ok(())
    }
}

impl fmt::Debug for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `.context(...)` / `.with_context(|| ...)` on any result whose error
/// converts into [`Error`].
pub trait Context<T> {
    fn context(self, context: impl fmt::Display) -> Result<T>;
    fn with_context<C: fmt::Display>(self, context: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl fmt::Display) -> Result<T> {
        self.map_err(|e| e.into().wrap(context))
    }

    fn with_context<C: fmt::Display>(self, context: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| e.into().wrap(context()))
    }
}

/// Returns early with an [`Error`] built like `format!`.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::msg(format!($($arg)*)))
    };
}
pub(crate) use bail;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_prints_outermost_first() {
        let r: std::result::Result<(), std::io::Error> =
            Err(std::io::Error::new(std::io::ErrorKind::NotFound, "gone"));
        let e = r
            .context("reading x")
            .context("bundling FullCar")
            .unwrap_err();
        assert_eq!(e.chain(), ["bundling FullCar", "reading x", "gone"]);
        assert_eq!(
            e.to_string(),
            "error: bundling FullCar\n  caused by: reading x\n  caused by: gone"
        );
    }
}
