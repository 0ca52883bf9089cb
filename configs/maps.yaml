# Issue 5, item 5: "maps no one else draws" — how large a delay and how much plant error each
# compensator tolerates. Loop of Fig 6.9 (Tower Trainer 60, the H∞ controller designed once for
# the nominal plant, dt = 50 ms, unit step r, no disturbance), 200 s per run.
#
# Grid: delay τ ∈ {0, 1, 2, 5, 10, 15} s (one case per compensator and delay: `<scheme>_t<τ>`)
#   × relative plant uncertainty u ∈ {0, 5, 10, 20} % (`sweep.grid.uncertainty`): every nonzero
#   plant coefficient c becomes c·(1 + δ), δ ~ U(−u, u) independently (docs/sweeps.md), 4 seeded
#   samples per point (the same 4 plants for every case). Models (SP, DOB, CDOB) stay the nominal
#   plant; the controller stays the nominal H∞ design.
# Why the delay is a case and not a grid axis: a sweep pins a predictor's model delay to the
#   nominal one, so `classical SP, τ_m = τ` is written per delay with its own `tau` (the oracle
#   SP), and `τ_m = 1.2 τ` is the SP with a 20 % too long model delay (identical to the exact one
#   at τ = 0). The adaptive SP needs no delay: tau_max = 16 s ≥ the largest τ.
# Status per sample: `diverged` when any loop signal leaves ±20 (20× the step; τ̂ must be finite);
#   a bounded run is `ok` even when it does not track. The map's performance number is the IAE of
#   e = r − y beyond the dead time, (IAE − τ)/IAE₀, IAE₀ the delay-free H∞ loop's IAE (the ideal
#   SP gives 1); its cells say how many samples stayed bounded.
# Fast (CI): τ ∈ {0, 10}, u ∈ {0, 10 %}, 1 sample, 120 s.
# Schemes: none; classical SP with τ_m = τ and τ_m = 1.2τ; CDOB with the (5-9) inverse; adaptive
#   SP (RLS, λ = 0.995); NMP-DOB (5-9); NMP-DOB + classical SP; NMP-DOB + adaptive SP as the
#   thesis builds it (Figs 6.2–6.5, λ = 0.999, P0 = 1e2 as in Fig 7.6); the same with our
#   `identified_model` variant of the adaptive SP.
# Measured: the thesis's adaptive SP closes the loop on the undelayed model output y_n = P_n·u,
#   and the DOB makes the plant act as Pm = P_n·A/N_P at low frequency (eq. 5-10, Q(0) = 1), so
#   NMP-DOB + adaptive SP settles at y = A(0)/N_P(0) = 10.431/12.449 = 0.838 for every delay and
#   every plant (the real plant drops out); the identified-model variant, whose predictor
#   correction has zero DC gain, reaches 1 (tests/sweeps/test_maps.py checks both).
name: maps
description: stability / performance map over delay × plant uncertainty for 9 compensator structures
time: {dt: 0.05, t_end: 200}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 0.0}
divergence: {bound: 20.0}
figure:
  kind: time
  signals: [y]
  title: "Delay × plant-uncertainty map: which compensator holds where"
  labels:   # one per scheme (its τ = 0 case names it)
    none_t0: "none"
    sp_t0: "SP, τ_m = τ"
    sp_wrong_t0: "SP, τ_m = 1.2τ"
    cdob_t0: "CDOB (5-9)"
    asp_t0: "adaptive SP"
    dob_t0: "NMP-DOB"
    dob_sp_t0: "DOB + SP"
    dob_asp_t0: "DOB + adapt. SP"
    dob_asp_id_t0: "DOB + adapt. SP\n(ident. model)"

sweep:
  kind: time
  figure: delay_map
  n: 4
  seed: 0
  uncertainty: {relative: 0.1, distribution: uniform}
  grid:
    uncertainty: [0.0, 0.05, 0.1, 0.2]
  record: {signals: [y], every: 20}
fast:
  time: {t_end: 120}
  sweep:
    n: 1
    grid: {uncertainty: [0.0, 0.1]}
    cases: [none_t0, none_t10, sp_t0, sp_t10, sp_wrong_t0, sp_wrong_t10, cdob_t0, cdob_t10, asp_t0, asp_t10, dob_t0, dob_t10, dob_sp_t0, dob_sp_t10, dob_asp_t0, dob_asp_t10, dob_asp_id_t0, dob_asp_id_t10]
cases:
  none_t0:
    delay: {type: constant, tau: 0.0}
  none_t1:
    delay: {type: constant, tau: 1.0}
  none_t2:
    delay: {type: constant, tau: 2.0}
  none_t5:
    delay: {type: constant, tau: 5.0}
  none_t10:
    delay: {type: constant, tau: 10.0}
  none_t15:
    delay: {type: constant, tau: 15.0}
  sp_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: smith, tau: 0.0}
  sp_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: smith, tau: 1.0}
  sp_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: smith, tau: 2.0}
  sp_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: smith, tau: 5.0}
  sp_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: smith, tau: 10.0}
  sp_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: smith, tau: 15.0}
  sp_wrong_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: smith, tau: 0.0}
  sp_wrong_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: smith, tau: 1.2}
  sp_wrong_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: smith, tau: 2.4}
  sp_wrong_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: smith, tau: 6.0}
  sp_wrong_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: smith, tau: 12.0}
  sp_wrong_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: smith, tau: 18.0}
  cdob_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: cdob, inverse: mp_approx, approximation: "5-9", q_tau: 0.1}
  cdob_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: cdob, inverse: mp_approx, approximation: "5-9", q_tau: 0.1}
  cdob_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: cdob, inverse: mp_approx, approximation: "5-9", q_tau: 0.1}
  cdob_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: cdob, inverse: mp_approx, approximation: "5-9", q_tau: 0.1}
  cdob_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: cdob, inverse: mp_approx, approximation: "5-9", q_tau: 0.1}
  cdob_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: cdob, inverse: mp_approx, approximation: "5-9", q_tau: 0.1}
  asp_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: adaptive_smith, tau_max: 16.0}
  asp_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: adaptive_smith, tau_max: 16.0}
  asp_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: adaptive_smith, tau_max: 16.0}
  asp_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: adaptive_smith, tau_max: 16.0}
  asp_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: adaptive_smith, tau_max: 16.0}
  asp_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: adaptive_smith, tau_max: 16.0}
  dob_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: dob, approximation: "5-9"}
  dob_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: dob, approximation: "5-9"}
  dob_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: dob, approximation: "5-9"}
  dob_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: dob, approximation: "5-9"}
  dob_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: dob, approximation: "5-9"}
  dob_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: dob, approximation: "5-9"}
  dob_sp_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: smith, tau: 0.0}
  dob_sp_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: smith, tau: 1.0}
  dob_sp_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: smith, tau: 2.0}
  dob_sp_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: smith, tau: 5.0}
  dob_sp_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: smith, tau: 10.0}
  dob_sp_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: smith, tau: 15.0}
  dob_asp_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0}
  dob_asp_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0}
  dob_asp_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0}
  dob_asp_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0}
  dob_asp_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0}
  dob_asp_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0}
  dob_asp_id_t0:
    delay: {type: constant, tau: 0.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0, variant: identified_model, delay_estimate: none}
  dob_asp_id_t1:
    delay: {type: constant, tau: 1.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0, variant: identified_model, delay_estimate: none}
  dob_asp_id_t2:
    delay: {type: constant, tau: 2.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0, variant: identified_model, delay_estimate: none}
  dob_asp_id_t5:
    delay: {type: constant, tau: 5.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0, variant: identified_model, delay_estimate: none}
  dob_asp_id_t10:
    delay: {type: constant, tau: 10.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0, variant: identified_model, delay_estimate: none}
  dob_asp_id_t15:
    delay: {type: constant, tau: 15.0}
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 16.0, forgetting: 0.999, p0: 100.0, variant: identified_model, delay_estimate: none}
