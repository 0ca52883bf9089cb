# Monte Carlo evaluation of the online delay estimates (issue 13), in the style of the
# delay-estimation literature: the RMS error of τ̂ over random plants, delays and noise levels.
# Loop: the FOPDT loop of configs/delay_steps.yaml (PI K = 2(10s + 1)/(10s) designed for the
# nominal 1/(10s + 1), a square-wave reference of period 40 s, dt = 0.1 s, 600 s), with per
# sample (SeedSequence(13).spawn(n)):
#   plant gain        k ~ U(0.7, 1.3)              (plant.num.0)
#   time constant     T ~ U(3, 30) s               (plant.den.0; the model stays 1/(10s + 1))
#   delay             τ ~ U(2, 30) s, constant     (delay.tau)
#   noise             U(±a), a ~ loguniform(1e-4, 1e-2), held 0.1 s; its own seed
# Every compensator keeps the nominal model (a sweep freezes it): the estimators see a gain and a
# lag error as well as the noise. Cases: delay_bank (delay_estimating_smith, grid 0 … 35 s every
# 0.1 s, increments over span = 0.5 s), delay_bank_span_dt (the same over one step: the noise
# the PI feeds back into y_n within a step makes lag 0 fit on slow, noisy plants),
# adaptive_sp (increments), adaptive_sp_taps (the SP's own FIR taps). The report gives,
# per estimator, the RMS of τ̂ − τ over t ≥ 100 s and over all samples (and its median, the share
# of samples within 10 %), from the sweep file.
name: delay_estimation_mc
description: Monte Carlo RMS error of the online delay estimates over random FOPDT plants, delays and noise levels
time: {dt: 0.1, t_end: 600}
plant: {type: tf, num: [1.0], den: [10.0, 1.0]}
controller: {type: tf, num: [20.0, 2.0], den: [10.0, 0.0], discretization: tustin}
reference: {type: square, offset: 0.5, amplitude: 0.5, period: 40.0}
delay: {type: constant, tau: 15.0}
noise: {type: uniform, amplitude: 1.0e-3, hold: 0.1}
divergence: {bound: 100.0}
analysis: {margins: false}
figure:
  kind: time
  signals: [smith/tau_hat]
  title: "Monte Carlo: online delay estimates τ̂ over random plants, delays and noise"
  colors: {delay_bank: green, delay_bank_span_dt: purple, adaptive_sp: blue,
           adaptive_sp_taps: orange}
  labels:
    delay_bank: "delay bank (Fig 3.4), increments over 0.5 s"
    delay_bank_span_dt: "delay bank, increments over one step (0.1 s)"
    adaptive_sp: "increments Δy_n → Δy"
    adaptive_sp_taps: "the SP's own FIR taps"
sweep:
  kind: time
  n: 100
  seed: 13
  uncertainty: null
  parameters:
    plant.num.0: {dist: uniform, low: 0.7, high: 1.3}
    plant.den.0: {dist: uniform, low: 3.0, high: 30.0}
    delay.tau: {dist: uniform, low: 2.0, high: 30.0}
    noise.amplitude: {dist: loguniform, low: 1.0e-4, high: 1.0e-2}
    noise.seed: {dist: seed}
  record: {signals: [smith/tau_hat], every: 10}
fast:
  sweep: {n: 10}
  time: {t_end: 300}
cases:
  delay_bank:
    compensators:
      - {type: delay_estimating_smith, tau_max: 35.0, tau_initial: 15.0, span: 0.5}
  delay_bank_span_dt:
    compensators:
      - {type: delay_estimating_smith, tau_max: 35.0, tau_initial: 15.0}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 35.0, sample_time: 0.5, forgetting: 0.995, p0: 100.0,
         delay_estimate: increments, delay_forgetting: 0.99}
  adaptive_sp_taps:
    compensators:
      - {type: adaptive_smith, tau_max: 35.0, sample_time: 0.5, forgetting: 0.995, p0: 100.0}
