//! Building a command line from flags, for launchers: a struct of flags
//! writes the arguments that parse back into it, so that no launcher types
//! a child's flags by hand.

use std::ffi::OsString;

/// A command line being written, flag by flag.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct ArgList(Vec<OsString>);

impl ArgList {
    /// `name value`.
    pub fn pair(&mut self, name: &str, value: impl Into<OsString>) {
        self.0.push(name.into());
        self.0.push(value.into());
    }

    /// `name value` if there is a value.
    pub fn opt<V: Into<OsString> + Clone>(&mut self, name: &str, value: Option<&V>) {
        if let Some(v) = value {
            self.pair(name, v.clone());
        }
    }

    /// `name value` for each value.
    pub fn each<V: Into<OsString> + Clone>(&mut self, name: &str, values: &[V]) {
        for v in values {
            self.pair(name, v.clone());
        }
    }

    /// `name` if set.
    pub fn flag(&mut self, name: &str, set: bool) {
        if set {
            self.0.push(name.into());
        }
    }

    /// `name value` with a number written so that it parses back to the
    /// same value (Rust's shortest round-trip form).
    pub fn num(&mut self, name: &str, value: impl std::fmt::Display) {
        self.pair(name, value.to_string());
    }

    /// Appends another list.
    pub fn extend(&mut self, more: Vec<OsString>) {
        self.0.extend(more);
    }

    /// The arguments.
    pub fn into_vec(self) -> Vec<OsString> {
        self.0
    }
}
