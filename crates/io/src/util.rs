//! Small helpers without a better home.

/// `YYYYmmdd-HHMMSS` in UTC for seconds since the Unix epoch (civil-from-days, H. Hinnant).
pub fn utc_stamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// How many characters of a name given by the user an error message repeats.
pub const NAME_CHARS: usize = 40;

/// `s` cut to its first `max` characters and "…" when it is longer, so that an error
/// about a name that is not one (a 100 kB `--preset`) stays one readable line.
pub fn clip(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        Some((at, _)) => format!("{}…", &s[..at]),
        None => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn clip_keeps_short_names_and_cuts_long_ones_on_a_character() {
        assert_eq!(super::clip("wobble", 40), "wobble");
        assert_eq!(super::clip(&"a".repeat(40), 40), "a".repeat(40));
        assert_eq!(
            super::clip(&"a".repeat(41), 40),
            format!("{}…", "a".repeat(40))
        );
        assert_eq!(super::clip("ééé", 2), "éé…");
    }

    #[test]
    fn stamps_known_dates() {
        assert_eq!(super::utc_stamp(0), "19700101-000000");
        // 2026-12-13 23:24:12 UTC.
        assert_eq!(super::utc_stamp(1_797_204_252), "20261213-232412");
        // 2000-02-29 12:00:00 UTC (a leap day).
        assert_eq!(super::utc_stamp(951_825_600), "20000229-120000");
    }
}
