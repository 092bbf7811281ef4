//! The 1 kHz control task's work and its timing record.
//!
//! The work is a rover's drive loop: a low-pass filter over a simulated gyro, proportional
//! steering toward the planner's latest waypoint and a PI loop per wheel on a first-order
//! motor model. It uses the FPU, so every preemption stacks the floating-point context.

use crate::hw::PERIOD_TICKS;

/// Direction of the next cells of the latest plan (cells, rows down and columns right).
#[derive(Clone, Copy, Default)]
pub struct Waypoint {
    /// Row offset.
    pub drow: f32,
    /// Column offset.
    pub dcol: f32,
}

/// Gyro filter taps.
const TAPS: usize = 16;

/// Control period (s).
const DT: f32 = 1.0e-3;

/// State of the simulated drive.
pub struct Drive {
    fir: [f32; TAPS],
    at: usize,
    noise: u32,
    heading: f32,
    wheel: [f32; 2],
    integral: [f32; 2],
}

impl Drive {
    /// Drive at rest.
    pub const fn new() -> Self {
        Self {
            fir: [0.0; TAPS],
            at: 0,
            noise: 0x1234_5678,
            heading: 0.0,
            wheel: [0.0; 2],
            integral: [0.0; 2],
        }
    }

    /// One control step toward `wp`; returns the mean wheel speed (telemetry).
    pub fn step(&mut self, wp: Waypoint) -> f32 {
        // Gyro: true turn rate plus deterministic noise, low-passed by a moving average.
        self.noise ^= self.noise << 13;
        self.noise ^= self.noise >> 17;
        self.noise ^= self.noise << 5;
        let noise = (self.noise >> 8) as f32 * (1.0 / 16_777_216.0) - 0.5;
        let rate = (self.wheel[1] - self.wheel[0]) * 0.5;
        self.fir[self.at] = rate + 0.05 * noise;
        self.at = (self.at + 1) % TAPS;
        let rate_est = self.fir.iter().sum::<f32>() * (1.0 / TAPS as f32);
        self.heading += rate_est * DT;

        // Steering: cross product of the heading's direction (small-angle) and the waypoint.
        let (hx, hy) = (1.0 - 0.5 * self.heading * self.heading, self.heading);
        let steer = (hx * wp.drow - hy * wp.dcol).clamp(-1.0, 1.0);
        let speed = if wp.drow == 0.0 && wp.dcol == 0.0 {
            0.0
        } else {
            0.4
        };
        let target = [speed - 0.2 * steer, speed + 0.2 * steer];

        // PI per wheel on a first-order motor (time constant 50 ms).
        for ((wheel, integral), target) in self.wheel.iter_mut().zip(&mut self.integral).zip(target)
        {
            let err = target - *wheel;
            *integral = (*integral + err * DT).clamp(-1.0, 1.0);
            let volts = (4.0 * err + 20.0 * *integral).clamp(-12.0, 12.0);
            *wheel += (volts * 0.1 - *wheel) * (DT / 0.05);
        }
        (self.wheel[0] + self.wheel[1]) * 0.5
    }
}

/// Timing of the control task over the run, in ticks of the 25 MHz clocks.
#[derive(Clone, Copy)]
pub struct Timing {
    /// TIMER0 time at which SysTick's period count starts (due times are `origin + k P`).
    origin: u32,
    /// Period index the next run should serve; `None` before the first run.
    expected: Option<u32>,
    /// Index of the first period served.
    first: u32,
    /// Periods from the first served one through the last (served or missed).
    pub periods: u32,
    /// Periods whose run did not complete before the next fell due, or never ran.
    pub missed: u32,
    /// Largest time from a period's due time to the start of its run.
    pub worst_latency: u32,
    /// Largest time from a period's due time to the end of its run.
    pub worst_response: u32,
}

impl Timing {
    /// A record whose period `k` falls due at TIMER0 time `origin + k * PERIOD_TICKS`.
    pub const fn new(origin: u32) -> Self {
        Self {
            origin,
            expected: None,
            first: 0,
            periods: 0,
            missed: 0,
            worst_latency: 0,
            worst_response: 0,
        }
    }

    /// Records one run that started `latency` ticks after its period fell due (SysTick's
    /// count, exact within the period) at TIMER0 time `now`, and ended `response` ticks
    /// after the due time, `overran` when the next period had already begun.
    pub fn record(&mut self, now: u32, latency: u32, response: u32, overran: bool) {
        // Which period fell due: TIMER0 counts whole periods that SysTick's count cannot see.
        let due = now.wrapping_sub(latency).wrapping_sub(self.origin);
        let k = (due + PERIOD_TICKS / 2) / PERIOD_TICKS;
        let expected = self.expected.unwrap_or(k);
        if self.expected.is_none() {
            self.first = k;
        }
        // Periods skipped entirely (their interrupt merged into a later one) are missed.
        self.missed += k.saturating_sub(expected);
        let late = k.saturating_sub(expected) * PERIOD_TICKS;
        if overran || response >= PERIOD_TICKS {
            self.missed += 1;
        }
        self.expected = Some(k + 1);
        self.periods = k + 1 - self.first;
        self.worst_latency = self.worst_latency.max(latency + late);
        self.worst_response = self.worst_response.max(response + late);
    }
}
