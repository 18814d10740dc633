//! The process's CPU time, for the benchmarks and profiling examples (the
//! machine is shared: CPU time is far less disturbed by other processes
//! than wall time).

// Each program that includes this file uses one clock or the other.
#![allow(dead_code)]

/// The process's CPU time so far in seconds (user + system, all threads,
/// those that ended included), from `/proc/self/stat` in clock ticks of
/// 10 ms; `None` where that file does not exist or cannot be read.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses): state is
    // the first, utime the 12th and stime the 13th.
    let (_, rest) = stat.rsplit_once(')')?;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

/// The process's CPU time so far in seconds (all threads), from the
/// process CPU clock at nanosecond resolution: for timing one short call
/// (a stage, a plan) where the 10 ms ticks of [`process_cpu_seconds`] are
/// too coarse.
pub fn precise_process_cpu_seconds() -> f64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ProcessCPUTime);
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}
