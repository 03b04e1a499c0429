//! How many cores other processes use, from Linux's `/proc/stat` (the whole machine) and
//! `/proc/self/stat` (this process, its threads and its waited-for children). The machine the
//! benchmarks run on is shared: a measurement states what else was running meanwhile.
//!
//! Used by `cargo xtask bench` around each phase and by `hpis-bench` around each timed run.
//! Without `/proc` every sample reads zero and the load is 0.

use std::time::Instant;

/// Busy and total jiffies of the whole machine and this process's own (plus its waited-for
/// children's), at one instant.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    busy: f64,
    total: f64,
    own: f64,
    /// When the sample was taken.
    pub at: Instant,
}

impl Sample {
    pub fn now() -> Sample {
        let stat = std::fs::read_to_string("/proc/stat").unwrap_or_default();
        let (busy, total) = machine_jiffies(&stat);
        let own_stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
        Sample {
            busy,
            total,
            own: own_jiffies(&own_stat),
            at: Instant::now(),
        }
    }
}

/// Busy and total jiffies of the `cpu ` line of `/proc/stat`.
fn machine_jiffies(stat: &str) -> (f64, f64) {
    let mut busy = 0.0;
    let mut total = 0.0;
    if let Some(line) = stat.lines().find(|l| l.starts_with("cpu ")) {
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .filter_map(|x| x.parse().ok())
            .collect();
        // user nice system idle iowait irq softirq steal (guest is inside user)
        for (i, x) in v.iter().take(8).enumerate() {
            total += x;
            if i != 3 && i != 4 {
                busy += x;
            }
        }
    }
    (busy, total)
}

/// utime + stime + cutime + cstime of `/proc/self/stat` (the command name, in brackets, may
/// hold spaces: the fields are counted after its closing bracket).
fn own_jiffies(stat: &str) -> f64 {
    stat.rsplit_once(')')
        .map(|(_, rest)| {
            let f: Vec<&str> = rest.split_whitespace().collect();
            // after ')': state(0) ... utime(11) stime(12) cutime(13) cstime(14)
            (11..15)
                .filter_map(|i| f.get(i).and_then(|x| x.parse::<f64>().ok()))
                .sum()
        })
        .unwrap_or(0.0)
}

/// The machine's logical cores.
fn ncpu() -> f64 {
    std::thread::available_parallelism().map_or(1.0, |n| n.get() as f64)
}

/// Cores used by other processes between two samples (children must have been waited for by
/// the second).
pub fn others(a: &Sample, b: &Sample) -> f64 {
    let total = b.total - a.total;
    if total <= 0.0 {
        return 0.0;
    }
    let per_core = total / ncpu();
    ((b.busy - a.busy) - (b.own - a.own)).max(0.0) / per_core
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn machine_jiffies_skip_idle_and_iowait() {
        let stat = "cpu  10 1 5 100 7 2 3 4 99 0\ncpu0 1 1 1 1 1 1 1 1\n";
        // busy: user nice system irq softirq steal; total: the first eight fields.
        assert_eq!(machine_jiffies(stat), (25.0, 132.0));
        assert_eq!(machine_jiffies("intr 1 2 3\n"), (0.0, 0.0));
    }

    #[test]
    fn own_jiffies_count_after_the_command_name() {
        let stat = "42 (a b) c) S 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15";
        // After the last ')': state, then fields 1 to 10, then utime 11 ... cstime 14.
        assert_eq!(own_jiffies(stat), 11.0 + 12.0 + 13.0 + 14.0);
        assert_eq!(own_jiffies(""), 0.0);
    }

    #[test]
    fn others_is_the_machine_minus_this_process() {
        let at = Instant::now();
        let a = Sample {
            busy: 0.0,
            total: 0.0,
            own: 0.0,
            at,
        };
        let n = ncpu();
        // One core's worth of busy jiffies over 100 jiffies per core, 40 of them this process's.
        let b = Sample {
            busy: 100.0,
            total: 100.0 * n,
            own: 40.0,
            at,
        };
        assert!((others(&a, &b) - 0.6).abs() < 1e-12);
        assert_eq!(others(&b, &a), 0.0);
    }
}
