//! The ledger of what one script has printed (main state and spawned threads together), capped at
//! [`PRINT_LIMIT_BYTES`]. A leaf: numbers in, a cut out, no Lua; `output` prints through it.

/// The most text one script may print, in bytes of its own text (the `[file] ` prefixes and the
/// escapes are not counted; each `print` call counts one byte for its newline). Past it one line
/// says the output was truncated and later prints are dropped.
pub const PRINT_LIMIT_BYTES: usize = 64 * 1024;

/// How much one script has printed, shared by its states.
#[derive(Debug, Default)]
pub(crate) struct Printed {
    bytes: usize,
    truncated: bool,
}

/// What may be printed of one `print` call's text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Admitted {
    /// All of it.
    All,
    /// At most its first `room` bytes, and then the line that says the output was truncated.
    Cut { room: usize },
    /// Nothing: the output was truncated before.
    Nothing,
}

impl Printed {
    /// Counts a `print` call of `len` bytes of text and says how much of it may be printed.
    pub(crate) fn admit(&mut self, len: usize) -> Admitted {
        if self.truncated {
            return Admitted::Nothing;
        }
        let room = PRINT_LIMIT_BYTES.saturating_sub(self.bytes);
        if len < room {
            self.bytes += len + 1;
            return Admitted::All;
        }
        self.bytes = PRINT_LIMIT_BYTES;
        self.truncated = true;
        Admitted::Cut { room }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_call_that_reaches_the_cap_is_cut_and_later_ones_dropped() {
        let mut printed = Printed::default();
        assert_eq!(printed.admit(PRINT_LIMIT_BYTES - 11), Admitted::All);
        // 10 bytes are left: a 10-byte call (with its newline) no longer fits whole.
        assert_eq!(printed.admit(10), Admitted::Cut { room: 10 });
        assert_eq!(printed.admit(0), Admitted::Nothing);
    }
}
