//! The record kept beside each cached forest: what it was trained on, by which code, how long
//! it took, and the hash of its bytes (which is how a damaged file is told from a good one).

use crate::recipe::{Recipe, Versions};
use serde::{Deserialize, Serialize};

/// The version of the record's format, raised when a field is removed or changes meaning.
pub const RECORD_FORMAT: u32 = 1;

/// What a cached forest was trained on and by what (the `.json` beside the `.forest`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// [`RECORD_FORMAT`] when written.
    pub format: u32,
    /// The recipe's key when it was trained ([`Recipe::key_with`] of `versions`).
    pub key: String,
    /// The recipe.
    pub recipe: Recipe,
    /// The code that trained it.
    pub versions: Versions,
    /// Frames rendered and trained on.
    pub frames: usize,
    /// Nodes per tree.
    pub nodes: Vec<usize>,
    /// Samples per tree.
    pub samples: Vec<usize>,
    /// Wall time of rendering and training, seconds.
    pub training_seconds: f64,
    /// Threads training used.
    pub threads: usize,
    /// When training finished, seconds since 1970 (UTC).
    pub trained_at: u64,
    /// Size of the forest file, bytes.
    pub forest_bytes: u64,
    /// [`handpose_depth::seed::hash_bytes`] of the forest file, 16 hex digits.
    pub forest_hash: String,
}

impl Record {
    /// Whether the code of this program would train the record's recipe to the same key, i.e.
    /// the forest is what this program would train: not if the trainer, the generator or the
    /// training set's code has changed since.
    pub fn is_current(&self) -> bool {
        self.recipe.key() == self.key
    }
}

/// `unix` seconds as `YYYY-MM-DD HH:MM UTC` (the proleptic Gregorian calendar).
pub fn utc_time(unix: u64) -> String {
    let (days, secs) = ((unix / 86_400) as i64, unix % 86_400);
    // Days since 1970-01-01 to a civil date (H. Hinnant's `civil_from_days`).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02} UTC",
        secs / 3600,
        secs % 3600 / 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_read_as_calendar_dates() {
        assert_eq!(utc_time(0), "1970-01-01 00:00 UTC");
        assert_eq!(utc_time(951_782_400), "2000-02-29 00:00 UTC");
        assert_eq!(utc_time(1_700_000_000), "2023-11-14 22:13 UTC");
    }
}
