//! CF time: calendar dates and the units of time coordinates (CF conventions section 4.4).
//!
//! A scene's simulated time `t` (s) counts from `time.start`, a date in the proleptic Gregorian
//! calendar (UTC); outputs name it `seconds since <start>`. A time coordinate read from a file is
//! either plain seconds of simulated time (units `s`, `seconds`) or `<unit> since <date>`
//! (`hours since 1900-01-01 00:00:00.0`, ERA5's), converted to simulated time through the
//! scene's start. Calendars: `standard`, `gregorian` (dates from 1582-10-15 on, where they agree
//! with the proleptic one) and `proleptic_gregorian`; others (`noleap`, `360_day`, ...) are
//! refused.

/// A calendar date as seconds since 1970-01-01 00:00:00 UTC (proleptic Gregorian, no leap seconds).
#[derive(Copy, Clone, Debug, PartialEq, PartialOrd)]
pub struct Epoch(pub f64);

/// The default `time.start`.
pub const DEFAULT_START: &str = "1970-01-01 00:00:00";

/// Days from 1970-01-01 to the date `y-m-d` (proleptic Gregorian; H. Hinnant's algorithm).
pub fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m as i64 + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The date `(y, m, d)` of a day count from 1970-01-01 (inverse of [`days_from_civil`]).
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (
        if m <= 2 {
            yoe + era * 400 + 1
        } else {
            yoe + era * 400
        },
        m,
        d,
    )
}

fn days_in_month(y: i64, m: u32) -> u32 {
    match m {
        4 | 6 | 9 | 11 => 30,
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        _ => 31,
    }
}

/// Parses a date `YYYY-MM-DD`, optionally followed (after a space or `T`) by `hh:mm[:ss[.f]]`
/// and a zone `Z`, `UTC`, `+hh[:mm]` or `-hh[:mm]` (one- or two-digit fields, as CF allows).
pub fn parse_date(s: &str) -> Result<Epoch, String> {
    let bad = || {
        format!(
            "{s:?} is not a date: YYYY-MM-DD, optionally with hh:mm:ss and a zone (Z, UTC, +hh:mm)"
        )
    };
    let t = s.trim();
    let (date, rest) = match t.find(['T', ' ']) {
        Some(i) => (&t[..i], t[i + 1..].trim()),
        None => (t, ""),
    };
    let dp: Vec<&str> = date.split('-').collect();
    let (neg, dp) = if dp.first() == Some(&"") {
        (true, &dp[1..])
    } else {
        (false, &dp[..])
    };
    if dp.len() != 3 {
        return Err(bad());
    }
    let num = |p: &str| -> Result<i64, String> {
        if p.is_empty() || !p.bytes().all(|b| b.is_ascii_digit()) || p.len() > 6 {
            return Err(bad());
        }
        p.parse().map_err(|_| bad())
    };
    let y = num(dp[0])? * if neg { -1 } else { 1 };
    let (mo, d) = (num(dp[1])?, num(dp[2])?);
    if !(1..=12).contains(&mo) || d < 1 || d > days_in_month(y, mo as u32) as i64 {
        return Err(bad());
    }
    // time of day and zone
    let (clock, zone) = split_zone(rest);
    let mut secs = 0.0;
    if !clock.is_empty() {
        let cp: Vec<&str> = clock.split(':').collect();
        if cp.len() < 2 || cp.len() > 3 {
            return Err(bad());
        }
        let (h, mi) = (num(cp[0])?, num(cp[1])?);
        let sec: f64 = match cp.get(2) {
            Some(p) => {
                let ok = !p.is_empty()
                    && p.bytes().all(|b| b.is_ascii_digit() || b == b'.')
                    && p.bytes().filter(|&b| b == b'.').count() <= 1;
                if !ok {
                    return Err(bad());
                }
                p.parse().map_err(|_| bad())?
            }
            None => 0.0,
        };
        if h > 24 || mi > 59 || !(0.0..61.0).contains(&sec) {
            return Err(bad());
        }
        secs = (h * 3600 + mi * 60) as f64 + sec;
    }
    let offset = match zone {
        "" | "Z" | "UTC" | "GMT" => 0.0,
        z => {
            let sign = match z.as_bytes()[0] {
                b'+' => 1.0,
                b'-' => -1.0,
                _ => return Err(bad()),
            };
            let zp: Vec<&str> = z[1..].split(':').collect();
            let (h, m) = match zp.as_slice() {
                [h] if h.len() == 4 => (num(&h[..2])?, num(&h[2..])?),
                [h] => (num(h)?, 0),
                [h, m] => (num(h)?, num(m)?),
                _ => return Err(bad()),
            };
            sign * (h * 3600 + m * 60) as f64
        }
    };
    let days = days_from_civil(y, mo as u32, d as u32);
    Ok(Epoch(days as f64 * 86400.0 + secs - offset))
}

/// Splits `hh:mm:ss<zone>` into the clock and the zone.
fn split_zone(rest: &str) -> (&str, &str) {
    let rest = rest.trim();
    if let Some(c) = rest
        .strip_suffix("UTC")
        .or_else(|| rest.strip_suffix("GMT"))
    {
        return (c.trim(), "UTC");
    }
    if let Some(c) = rest.strip_suffix('Z') {
        return (c.trim(), "Z");
    }
    // a sign after the clock's first digit starts the zone (`12:00:00+01:00`, `12:00 -1`)
    match rest
        .char_indices()
        .skip(1)
        .find(|(_, c)| *c == '+' || *c == '-')
    {
        Some((i, _)) => (rest[..i].trim(), rest[i..].trim()),
        None => (rest, ""),
    }
}

/// Formats an epoch as `YYYY-MM-DD hh:mm:ss` (fractional seconds kept if any).
pub fn format_date(e: Epoch) -> String {
    let days = (e.0 / 86400.0).floor();
    let secs = e.0 - days * 86400.0;
    let (y, m, d) = civil_from_days(days as i64);
    let (h, mi) = ((secs / 3600.0).floor(), ((secs % 3600.0) / 60.0).floor());
    let s = secs - h * 3600.0 - mi * 60.0;
    let sec = if s.fract() == 0.0 {
        format!("{:02}", s as u32)
    } else {
        format!("{s:09.6}")
    };
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{sec}",
        h as u32, mi as u32
    )
}

/// A time coordinate's units: seconds per unit, and the reference date (`None`: plain seconds of
/// simulated time).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TimeUnits {
    pub seconds_per_unit: f64,
    pub since: Option<Epoch>,
}

/// Seconds in one of CF's time units (`s`, `seconds`, `min`, `hours`, `days`, ...).
fn unit_seconds(u: &str) -> Option<f64> {
    Some(match u.to_ascii_lowercase().as_str() {
        "s" | "sec" | "secs" | "second" | "seconds" => 1.0,
        "min" | "mins" | "minute" | "minutes" => 60.0,
        "h" | "hr" | "hrs" | "hour" | "hours" => 3600.0,
        "d" | "day" | "days" => 86400.0,
        _ => return None,
    })
}

/// Parses the `units` (and `calendar`) of a time coordinate.
pub fn parse_time_units(units: &str, calendar: Option<&str>) -> Result<TimeUnits, String> {
    let cal = calendar.map(|c| c.trim().to_ascii_lowercase());
    if let Some(c) = &cal
        && !matches!(c.as_str(), "standard" | "gregorian" | "proleptic_gregorian")
    {
        return Err(format!(
            "calendar {c:?} is not supported: standard, gregorian or proleptic_gregorian"
        ));
    }
    let u = units.trim();
    let (unit, since) = match u.split_once(" since ") {
        Some((a, b)) => (a.trim(), Some(b.trim())),
        None => (u, None),
    };
    let seconds_per_unit = unit_seconds(unit).ok_or_else(|| {
        format!(
            "units {units:?}: a time in s (\"s\", \"seconds\") or \"<seconds|minutes|hours|days> since <date>\""
        )
    })?;
    let since = match since {
        Some(d) => {
            let e = parse_date(d).map_err(|m| format!("units {units:?}: {m}"))?;
            // before 1582-10-15 the standard calendar is the Julian one
            if cal.as_deref() != Some("proleptic_gregorian")
                && e.0 < days_from_civil(1582, 10, 15) as f64 * 86400.0
            {
                return Err(format!(
                    "units {units:?}: a reference date before 1582-10-15 needs calendar = \"proleptic_gregorian\""
                ));
            }
            Some(e)
        }
        None => None,
    };
    Ok(TimeUnits {
        seconds_per_unit,
        since,
    })
}

impl TimeUnits {
    /// Simulated time (s since `start`) of a coordinate value.
    pub fn to_run_time(&self, v: f64, start: Epoch) -> f64 {
        match self.since {
            // the offset first: `hours since 1900` of recent dates are large, the run's offset
            // of similar size
            Some(e) => (e.0 - start.0) + v * self.seconds_per_unit,
            None => v * self.seconds_per_unit,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_days_round_trip_and_known_dates() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(days_from_civil(1900, 1, 1), -25_567);
        for z in [
            -800_000, -25_567, -1, 0, 1, 11_016, 11_017, 19_000, 2_000_000,
        ] {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m, d), z);
        }
    }

    #[test]
    fn dates_with_clock_and_zone() {
        assert_eq!(parse_date("1970-01-01").unwrap(), Epoch(0.0));
        assert_eq!(parse_date("1970-1-2 0:0:0").unwrap(), Epoch(86400.0));
        assert_eq!(parse_date("1970-01-01T01:00:00Z").unwrap(), Epoch(3600.0));
        assert_eq!(parse_date("1970-01-01 01:00:00.5").unwrap(), Epoch(3600.5));
        assert_eq!(parse_date("1970-01-01 01:00:00+01:00").unwrap(), Epoch(0.0));
        assert_eq!(parse_date("1970-01-01 00:00:00 UTC").unwrap(), Epoch(0.0));
        assert_eq!(
            parse_date("2020-02-29 12:00").unwrap().0,
            days_from_civil(2020, 2, 29) as f64 * 86400.0 + 43200.0
        );
        for bad in [
            "2021-02-29",
            "1970-13-01",
            "yesterday",
            "1970-01-01 25:00",
            "1970-01",
        ] {
            assert!(parse_date(bad).is_err(), "{bad}");
        }
        let e = parse_date("2021-07-04 06:30:15").unwrap();
        assert_eq!(format_date(e), "2021-07-04 06:30:15");
        assert_eq!(parse_date(&format_date(e)).unwrap(), e);
    }

    #[test]
    fn time_units_to_run_time() {
        let start = parse_date("1900-01-02").unwrap();
        let era5 =
            parse_time_units("hours since 1900-01-01 00:00:00.0", Some("gregorian")).unwrap();
        assert_eq!(era5.to_run_time(24.0, start), 0.0);
        assert_eq!(era5.to_run_time(25.5, start), 5400.0);
        let plain = parse_time_units("s", None).unwrap();
        assert_eq!(plain.to_run_time(42.0, start), 42.0);
        assert_eq!(
            parse_time_units("days", None)
                .unwrap()
                .to_run_time(1.0, start),
            86400.0
        );
        assert!(parse_time_units("fortnights since 1900-01-01", None).is_err());
        assert!(parse_time_units("days since 1900-01-01", Some("noleap")).is_err());
        assert!(parse_time_units("days since 1000-01-01", None).is_err());
        assert!(parse_time_units("days since 1000-01-01", Some("proleptic_gregorian")).is_ok());
    }
}
