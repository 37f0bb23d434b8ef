//! UTC calendar time from `SystemTime`, by hand (no chrono).

use std::time::{SystemTime, UNIX_EPOCH};

/// A UTC instant split into calendar fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Utc {
    pub year: i64,
    pub month: u8,
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    pub second: u8,
}

impl Utc {
    /// The calendar date and time of `secs` seconds after 1970-01-01T00:00:00Z
    /// (proleptic Gregorian calendar, no leap seconds, as POSIX time is).
    pub fn from_unix(secs: i64) -> Utc {
        let days = secs.div_euclid(86_400);
        let rem = secs.rem_euclid(86_400);
        // Howard Hinnant's civil_from_days.
        let z = days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z.rem_euclid(146_097); // [0, 146096]
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // [0, 365]
        let mp = (5 * doy + 2) / 153; // [0, 11], March based
        let day = doy - (153 * mp + 2) / 5 + 1; // [1, 31]
        let month = if mp < 10 { mp + 3 } else { mp - 9 }; // [1, 12]
        let year = yoe + era * 400 + i64::from(month <= 2);
        Utc {
            year,
            month: month as u8,
            day: day as u8,
            hour: (rem / 3600) as u8,
            minute: (rem % 3600 / 60) as u8,
            second: (rem % 60) as u8,
        }
    }

    /// Now, or `SOURCE_DATE_EPOCH` (seconds since the epoch) when that is
    /// set, for reproducible packages.
    pub fn now() -> Utc {
        let secs = std::env::var("SOURCE_DATE_EPOCH")
            .ok()
            .and_then(|s| s.trim().parse::<i64>().ok())
            .unwrap_or_else(|| match SystemTime::now().duration_since(UNIX_EPOCH) {
                Ok(d) => d.as_secs() as i64,
                Err(e) => -(e.duration().as_secs_f64().ceil() as i64),
            });
        Utc::from_unix(secs)
    }

    /// xs:dateTime in UTC, e.g. `2024-02-29T23:59:58Z`.
    pub fn xs_date_time(&self) -> String {
        format!(
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_instants() {
        let cases = [
            (0, "1970-01-01T00:00:00Z"),
            (951_782_400, "2000-02-29T00:00:00Z"),
            (1_709_251_198, "2024-02-29T23:59:58Z"),
            (1_709_251_200, "2024-03-01T00:00:00Z"),
            (1_735_689_599, "2024-12-31T23:59:59Z"),
            (4_102_444_800, "2100-01-01T00:00:00Z"),
            (-1, "1969-12-31T23:59:59Z"),
            (253_402_300_799, "9999-12-31T23:59:59Z"),
        ];
        for (secs, text) in cases {
            assert_eq!(Utc::from_unix(secs).xs_date_time(), text, "{secs}");
        }
    }

    #[test]
    fn every_day_for_a_few_centuries_is_consecutive() {
        let mut prev = Utc::from_unix(-86_400 * 365 * 100);
        let mut secs = -86_400 * 365 * 100;
        while secs < 86_400 * 365 * 200 {
            secs += 86_400;
            let d = Utc::from_unix(secs);
            let next_day = d.day == prev.day + 1 && d.month == prev.month && d.year == prev.year;
            let next_month = d.day == 1 && d.month == prev.month % 12 + 1;
            assert!(next_day || next_month, "{prev:?} -> {d:?}");
            if d.month == 1 && d.day == 1 {
                assert_eq!(d.year, prev.year + 1);
            }
            let leap = (d.year % 4 == 0 && d.year % 100 != 0) || d.year % 400 == 0;
            if d.month == 3 && d.day == 1 {
                assert_eq!(prev.day, if leap { 29 } else { 28 }, "{}", d.year);
            }
            prev = d;
        }
    }
}
