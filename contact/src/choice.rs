//! The laws of each slot by name: what a scenario may write as `normal`, `tangential` and
//! `rolling`. A new law is a variant here and a match arm where the model is built; every
//! layer above reads the names from this list.

/// Declares a choice of laws: the enum, its names, `parse` and `name`.
macro_rules! choice {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $name {
            $($(#[$vdoc])* $variant),+
        }

        impl $name {
            /// Every choice, in the order the documentation lists them.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The choice called `name`, if there is one.
            pub fn parse(name: &str) -> Option<Self> {
                Self::ALL.iter().copied().find(|c| c.name() == name)
            }

            /// Its name in a scenario file.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text),+
                }
            }

            /// The names, quoted, as an error message lists them (`"hertz" or "linear"`).
            pub fn names() -> String {
                let q: Vec<String> = Self::ALL.iter().map(|c| format!("\"{}\"", c.name())).collect();
                match q.split_last() {
                    Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                    _ => q.join(""),
                }
            }
        }
    };
}

choice!(
    /// The normal law.
    NormalChoice {
        /// Classical Hertz with E* and R* of the pair ([`crate::Hertz`]).
        Hertz = "hertz",
        /// A constant-stiffness spring ([`crate::LinearSpring`]).
        Linear = "linear",
    }
);

choice!(
    /// The tangential law.
    TangentialChoice {
        /// Mindlin's no-slip stiffness 8 G* a, for Hertz ([`crate::Mindlin`]).
        Mindlin = "mindlin",
        /// A constant-stiffness spring ([`crate::LinearShear`]).
        Linear = "linear",
    }
);

choice!(
    /// The rolling law.
    RollingChoice {
        /// No rolling resistance.
        None = "none",
        /// PFC's bend-only elastic-plastic spring ([`crate::RollingSpring`]).
        RrLinear = "rrlinear",
    }
);

impl NormalChoice {
    /// The tangential law that goes with this normal law unless one is named.
    pub fn default_tangential(self) -> TangentialChoice {
        match self {
            NormalChoice::Hertz => TangentialChoice::Mindlin,
            NormalChoice::Linear => TangentialChoice::Linear,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_unknown_names_do_not() {
        for c in NormalChoice::ALL {
            assert_eq!(NormalChoice::parse(c.name()), Some(*c));
        }
        for c in RollingChoice::ALL {
            assert_eq!(RollingChoice::parse(c.name()), Some(*c));
        }
        assert_eq!(
            TangentialChoice::parse("mindlin"),
            Some(TangentialChoice::Mindlin)
        );
        assert_eq!(NormalChoice::parse("Hertz"), None);
        assert_eq!(NormalChoice::names(), "\"hertz\" or \"linear\"");
        assert_eq!(
            NormalChoice::Linear.default_tangential(),
            TangentialChoice::Linear
        );
    }
}
