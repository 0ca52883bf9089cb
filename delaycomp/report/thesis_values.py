"""The numbers and claims the thesis states, copied into the package once.

The project never reads the thesis at run or test time; the report (``delaycomp report``) compares
trace files against these entries. Each entry records where the thesis says it (figure, equation
or section), the value as printed, its unit and the thesis's own wording, so a reader can check
the copy against the thesis without opening anything else.

Numbers printed with finite precision carry the tolerance that precision implies (half a unit in
the last printed digit: "38.5 dB" means 38.45 … 38.55 dB); qualitative claims ("loses its
stability") carry ``value`` as a short string and no tolerance.

>>> THESIS_VALUES["fig5_3.gm"].value
38.5
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from decimal import Decimal
from types import MappingProxyType
from typing import Any

__all__ = ["THESIS_VALUES", "ThesisValue", "stated_tolerance", "thesis_value"]


def stated_tolerance(stated: str) -> float:
    """Half a unit in the last printed digit of a number as the thesis prints it.

    Parameters
    ----------
    stated : str
        The number as printed, e.g. ``"38.5"``, ``"1.84e-06"``, ``"7047"``.

    Returns
    -------
    float
        ``0.05`` for ``"38.5"``, ``5e-09`` for ``"1.84e-06"``, ``0.5`` for ``"7047"``
        (same unit as the number).
    """
    exponent = Decimal(stated.strip()).as_tuple().exponent
    return 0.5 * 10.0 ** int(exponent)


@dataclass(frozen=True)
class ThesisValue:
    """One value or claim the thesis states.

    Attributes
    ----------
    id : str
        Key in :data:`THESIS_VALUES`, ``<figure or equation>.<quantity>``.
    location : str
        Where the thesis states it, e.g. ``"Section 5.2.2, Figure 5.3"`` or ``"Eq. (5-1)"``.
    quantity : str
        What the value is.
    value : float, tuple of float or str
        The value (coefficient tuples in descending powers of s; a short string for a
        qualitative claim).
    unit : str
        Unit of ``value`` (``""`` for dimensionless, ``"-"`` for a qualitative claim).
    wording : str
        The thesis's sentence or caption, verbatim (LaTeX simplified to plain text).
    stated : str
        The value as printed (numbers only; ``""`` otherwise).
    tol : float or None
        Absolute tolerance implied by the printed precision (:func:`stated_tolerance`); 0 for
        set-up values the thesis chooses (delays, run counts: compared exactly); None for
        qualitative claims and coefficient tuples.
    note : str
        Anything a reader of the value must know (e.g. a pole the thesis places in the RHP).
    """

    id: str
    location: str
    quantity: str
    value: Any
    unit: str
    wording: str
    stated: str = ""
    tol: float | None = None
    note: str = ""

    @property
    def qualitative(self) -> bool:
        """True for a claim stated in words, not as a number."""
        return isinstance(self.value, str)


def _number(id: str, location: str, quantity: str, stated: str, unit: str, wording: str,
            note: str = "", *, exact: bool = False) -> ThesisValue:
    # ``exact``: a set-up value the thesis chooses (a delay, a run count), not a result it
    # measured; the printed precision then says nothing about a tolerance, so compare exactly.
    return ThesisValue(id=id, location=location, quantity=quantity, value=float(stated),
                       unit=unit, wording=wording, stated=stated,
                       tol=0.0 if exact else stated_tolerance(stated), note=note)


def _coeffs(id: str, location: str, quantity: str, coeffs: tuple[float, ...], wording: str,
            note: str = "") -> ThesisValue:
    return ThesisValue(id=id, location=location, quantity=quantity, value=coeffs, unit="",
                       wording=wording, note=note)


def _claim(id: str, location: str, quantity: str, claim: str, wording: str,
           note: str = "") -> ThesisValue:
    return ThesisValue(id=id, location=location, quantity=quantity, value=claim, unit="-",
                       wording=wording, note=note)


_MARGINS_53 = ("The Nyquist diagram of the nominal system is shown in Figure 5.3. The gain and "
               "phase margins of the system are calculated as 38.5 dB and 76.1 deg, respectively.")
_FIG75_TEXT = ("Figure 7.5 shows the case where the time delay is τ = 10 s and the input "
               "disturbance is injected to the control signal of the system. As can be seen from "
               "the figure, the efficiency of the adaptive SP is tested design under time delay "
               "and disturbance. Similarly, Figure 7.6 shows system response with the same time "
               "delay and disturbance value with the presence of new controller structure. As can "
               "be seen from the system responses, when both designs are used in combination, the "
               "system exhibits better tracking performance with the presence of time delay and "
               "disturbance.")
_FIG75_CAPTION = ("Figure 7.5. Closed loop responses of the system. Blue and red curves show system "
                  "responses in the presence and absence of new adaptive SP design, "
                  "respectively.")
_FIG76_CAPTION = ("Figure 7.6. Closed loop responses of the system. Blue and red curves show system "
                  "responses in the presence and absence of new control structure, respectively.")
_SEC73_SIGNALS = ("R(t) = step(t) is given to the system as a reference input. Artificial input "
                  "disturbance is chosen as d = sin(t).")
_SEC74 = ("The results show that in the presence of disturbance and time delay, adaptive SP "
          "design alone is not sufficient, but effective time delay and disturbance elimination "
          "can be achieved when NMP-DOB design is combined with adaptive SP.")
_FIG66_TEXT = ("In Figure 6.6 and Figure 6.7, it is observed how robust the system is against "
               "delays in the presence of the controller designed using the H∞ synthesis method. "
               "Time delay values are chosen as τ = 0.1 s and 1 s, respectively. The reference "
               "input is a step signal.")
_FIG66_CAPTION = ("Figure 6.6. Closed loop responses of the system. Red and green curves show "
                  "system responses in the presence and absence of τ = 0.1 s, respectively.")
_FIG67_CAPTION = ("Figure 6.7. Closed loop responses of the system. Red and green curves show "
                  "system responses in the presence and absence of τ = 1 s, respectively.")
_FIG68_TEXT = ("In Figure 6.8 the responses of nominal and delayed real systems are compared by "
               "choosing τ = 10 s. As can be seen from the figure, the system response loses its "
               "stability at high delay values and the controller cannot perform the "
               "satisfactory performance.")
_FIG68_CAPTION = ("Figure 6.8. Closed loop responses of the system. Red and green curves show "
                  "system responses in the presence and absence of τ = 10 s, respectively.")
_FIG69_TEXT = ("In Figure 6.9, the response of the closed loop system in which this design is used "
               "and the response of the system obtained in the presence of the controller only are "
               "compared. As can be seen from the figure, the new adaptive SP design ensures a "
               "stable response from the system by eliminating the deteriorating effect of the "
               "delay without the need for the actual delay information, even at high delay "
               "values.")
_FIG69_CAPTION = ("Figure 6.9. Closed loop responses of the system. Red and blue curves show system "
                  "responses when τ = 10 s. The loop in the presence (blue) and absence (red) of "
                  "new SP approach produces radically different responses.")
_FIG610_TEXT = ("After the tests with constant time delay, the new adaptive SP design was tested by "
                "using varying time delays. For this purpose, the varying artificial delay shown "
                "in Figure 6.10 is used.")
_FIG610_CAPTION = "Figure 6.10. Artificial varying time delay."
_FIG611_TEXT = ("In Figure 6.11, the response of the closed loop system in which this design is "
                "used and the response of the system obtained in the presence of the controller "
                "only are compared. As can be seen from the figure, the new design eliminates the "
                "negative effect of the varying time delay.")
_FIG611_CAPTION = ("Figure 6.11. Closed loop responses of the system. Red and blue curves show "
                   "system responses under artificial varying time delay. The loop in the presence "
                   "(blue) and absence (red) of new SP approach produces radically different "
                   "responses.")
_EQ51 = ("P_n(s) = h(s)/δ_e(s) = (-34.16s^3 - 144.4s^2 + 7047s + 557.2) / "
         "(s^5 + 13.18s^4 + 95.93s^3 + 14.61s^2 + 31.94s)   (5-1)")
_RHP = ("This transfer function's denominator degree is 5 and it has 3 zeros in total. One of "
        "these zeros is in the RHP and its value is approximately 12.449088.")
_WS = "W_S(s) = (s^2 + 1.84s + 0.846) / (0.001s^3 + 1.002s^2 + 1.84s + 1.84e-06)   (5-5)"
_WT = "W_T(s) = s/5 * s/(s - 0.001)   (5-5)"
_EQ59 = "N_approx/D_approx = (-0.183s^2 - 5.486s - 72.63) / (s + 6.963)   (5-9)"
_EQ512 = "N/D = (-s + 25) / (s^2 + 15s + 50)   (5-12)"
_EQ513 = "(s - 25) ≈ -0.2940 (s^2 + 100s + 10) / (s + 1)   (5-13)"
_EQ514 = "(s - 25) ≈ (-2.764s^2 - 24.98s - 0.4944) / (s + 0.01978)   (5-14)"
_MC = ("Then 100 MC runs are executed with 10% uncertainty and the Nyquist diagrams are obtained "
       "as seen in Figure 5.4.")
_MC_LOC = "Section 5.2.2, Figure 5.4 (repeated for the NMP-DOB in Section 5.3, Figure 5.8)"
_FIG57 = ("By using the inner loop equation in (5-10), the Nyquist diagram for the DOB with the "
          "nominal system is examined and the diagram in Figure 5.7 is obtained. The gain and "
          "phase margins of the system are calculated as infinite and 90 deg, respectively")
_SEC54 = ("During the tests the reference signal, input disturbances and output disturbances are "
          "defined as r(t) = step(t), d(t) = sin(t) and σ(t) is the output measurement noise, "
          "which has uniform distribution in between ±1e-3, respectively.")
_SEC53 = ("x_amp(w) and x_phase(w) are chosen as exp(-10 * w) and 10, respectively. The estimation "
          "is realized non-causal by selecting the numerator degree 2 and denominator degree 1 of "
          "the MP transfer function.")
_BW = ("This figure also shows us that the new DOB design has a bandwidth of 12 rad/sec and "
       "system responses are acceptable at frequencies below this value [2].")

_ENTRIES = (
    # --- Figure 5.3: loop margins of the nominal H∞ loop -----------------------------------
    _number("fig5_3.gm", "Section 5.2.2, Figure 5.3", "gain margin of the nominal loop",
            "38.5", "dB", _MARGINS_53),
    _number("fig5_3.pm", "Section 5.2.2, Figure 5.3", "phase margin of the nominal loop",
            "76.1", "deg", _MARGINS_53),
    # --- Figure 5.7: NMP-DOB inner loop ---------------------------------------------------
    ThesisValue(id="fig5_7.gm", location="Section 5.3, Figure 5.7",
                quantity="gain margin of the NMP-DOB inner loop (5-10)", value=float("inf"),
                unit="dB", wording=_FIG57, stated="infinite"),
    _number("fig5_7.pm", "Section 5.3, Figure 5.7",
            "phase margin of the NMP-DOB inner loop (5-10)", "90", "deg", _FIG57),
    # --- Monte Carlo robustness runs --------------------------------------------------------
    _number("mc.runs", _MC_LOC, "number of Monte Carlo runs", "100", "", _MC, exact=True),
    _number("mc.uncertainty", _MC_LOC, "parameter uncertainty of the Monte Carlo runs", "10",
            "%", _MC, exact=True,
            note="the thesis does not say which parameters or which distribution"),
    # --- Figures 6.6–6.8: the H∞ loop under input delay -------------------------------------
    _number("fig6_6.tau", "Section 6.3, Figure 6.6", "input delay", "0.1", "s", _FIG66_CAPTION,
            exact=True),
    _claim("fig6_6.behaviour", "Section 6.3, Figure 6.6",
           "delayed response compared with the undelayed one", "robust",
           _FIG66_TEXT + " " + _FIG66_CAPTION,
           note="read as: stable, and the delayed response stays close to the undelayed one"),
    _number("fig6_7.tau", "Section 6.3, Figure 6.7", "input delay", "1", "s", _FIG67_CAPTION,
            exact=True),
    _claim("fig6_7.behaviour", "Section 6.3, Figure 6.7",
           "delayed response compared with the undelayed one", "stable",
           _FIG66_TEXT + " " + _FIG67_CAPTION,
           note="the text groups τ = 1 s with τ = 0.1 s under 'how robust the system is'; "
                "it states no number for either"),
    _number("fig6_8.tau", "Section 6.3, Figure 6.8", "input delay", "10", "s", _FIG68_CAPTION,
            exact=True),
    _claim("fig6_8.behaviour", "Section 6.3, Figure 6.8",
           "delayed response compared with the undelayed one", "loses its stability",
           _FIG68_TEXT + " " + _FIG68_CAPTION),
    # --- Figures 6.9–6.11: the adaptive Smith predictor --------------------------------------
    _number("fig6_9.tau", "Section 6.3, Figure 6.9", "input delay", "10", "s", _FIG69_CAPTION,
            exact=True),
    _claim("fig6_9.behaviour", "Section 6.3, Figure 6.9", "response with the adaptive SP",
           "stable response without the actual delay information, even at high delay values",
           _FIG69_TEXT + " " + _FIG69_CAPTION,
           note="read as: the adaptive SP case does not diverge and settles at the reference "
                "(ours: within 2 % of the unit step); no number is stated"),
    _claim("fig6_9.without", "Section 6.3, Figures 6.8, 6.9", "response without the SP",
           "loses its stability (Fig 6.8); “radically different” from the new SP's (Fig 6.9)",
           _FIG68_TEXT + " " + _FIG69_CAPTION),
    _claim("fig6_9.colors", "Section 6.3, Figure 6.9", "curve colours",
           "red: without the new SP, blue: with it", _FIG69_CAPTION),
    _claim("fig6_10.profile", "Section 6.3, Figure 6.10", "the varying delay",
           "an artificial varying delay (shown, no formula or values given)",
           _FIG610_TEXT + " " + _FIG610_CAPTION,
           note="ours: τ(t) = 8 + 2 sin(2πt/80) s; the thesis's reference signal for Figs "
                "6.10/6.11 is not stated either"),
    _claim("fig6_11.behaviour", "Section 6.3, Figure 6.11", "response with the adaptive SP under "
           "the varying delay", "eliminates the negative effect of the varying time delay",
           _FIG611_TEXT + " " + _FIG611_CAPTION,
           note="read as: stable (where the loop without it is not), and as good as a Smith "
                "predictor that is given the true τ(t)"),
    _claim("fig6_11.colors", "Section 6.3, Figure 6.11", "curve colours",
           "red: without the new SP, blue: with it", _FIG611_CAPTION),
    _claim("sec6_3.colors", "Section 6.3, Figures 6.6–6.8", "curve colours",
           "red: with delay, green: without delay", _FIG66_CAPTION),
    # --- Eq. (5-1): the Tower Trainer 60 altitude plant -------------------------------------
    _coeffs("eq5_1.num", "Section 5.2.1, Eq. (5-1)", "plant numerator, descending powers of s",
            (-34.16, -144.4, 7047.0, 557.2), _EQ51),
    _coeffs("eq5_1.den", "Section 5.2.1, Eq. (5-1)", "plant denominator, descending powers of s",
            (1.0, 13.18, 95.93, 14.61, 31.94, 0.0), _EQ51,
            note="the trailing 0 is the free integrator (the 31.94s term has no constant)"),
    _number("eq5_1.rhp_zero", "Section 5.2.1, Eq. (5-1)", "right-half-plane zero of the plant",
            "12.449088", "rad/s", _RHP,
            note="'approximately': the root of the printed numerator is the reference"),
    # --- Eq. (5-5): H∞ weights ----------------------------------------------------------------
    _coeffs("eq5_5.ws_num", "Section 5.2.2, Eq. (5-5)", "W_S numerator, descending powers of s",
            (1.0, 1.84, 0.846), _WS),
    _coeffs("eq5_5.ws_den", "Section 5.2.2, Eq. (5-5)", "W_S denominator, descending powers of s",
            (0.001, 1.002, 1.84, 1.84e-06), _WS),
    _coeffs("eq5_5.wt_num", "Section 5.2.2, Eq. (5-5)", "W_T numerator, descending powers of s",
            (1.0, 0.0, 0.0), _WT),
    _coeffs("eq5_5.wt_den", "Section 5.2.2, Eq. (5-5)", "W_T denominator, descending powers of s",
            (5.0, -0.005), _WT,
            note="W_T = s^2/(5(s - 0.001)) as printed: a pole at s = +0.001 (right half plane)"),
    # --- Section 5.3: MP approximation of the RHP zero ---------------------------------------
    _claim("sec5_3.weights", "Section 5.3, Eq. (5-7)/(5-8)", "cost-function weights",
           "x_amp(w) = exp(-10 w), x_phase(w) = 10", _SEC53),
    _coeffs("eq5_9.num", "Section 5.3, Eq. (5-9)",
            "MP approximation of (s - 12.449088): numerator, descending powers of s",
            (-0.183, -5.486, -72.63), _EQ59),
    _coeffs("eq5_9.den", "Section 5.3, Eq. (5-9)",
            "MP approximation of (s - 12.449088): denominator, descending powers of s",
            (1.0, 6.963), _EQ59),
    _number("fig5_5.bandwidth", "Section 5.3, Figure 5.5", "bandwidth of the NMP-DOB design",
            "12", "rad/s", _BW),
    # --- Eqs. (5-12)–(5-14): the test system of reference [2] -------------------------------
    _coeffs("eq5_12.num", "Section 5.4, Eq. (5-12)", "test NMP system numerator",
            (-1.0, 25.0), _EQ512),
    _coeffs("eq5_12.den", "Section 5.4, Eq. (5-12)", "test NMP system denominator",
            (1.0, 15.0, 50.0), _EQ512),
    _number("eq5_13.gain", "Section 5.4, Eq. (5-13)",
            "original-method MP approximation of (s - 25): gain", "-0.2940", "", _EQ513),
    _coeffs("eq5_13.num", "Section 5.4, Eq. (5-13)",
            "original-method MP approximation of (s - 25): numerator (before the gain)",
            (1.0, 100.0, 10.0), _EQ513),
    _coeffs("eq5_13.den", "Section 5.4, Eq. (5-13)",
            "original-method MP approximation of (s - 25): denominator", (1.0, 1.0), _EQ513),
    _coeffs("eq5_14.num", "Section 5.4, Eq. (5-14)",
            "modified-method MP approximation of (s - 25): numerator",
            (-2.764, -24.98, -0.4944), _EQ514),
    _coeffs("eq5_14.den", "Section 5.4, Eq. (5-14)",
            "modified-method MP approximation of (s - 25): denominator", (1.0, 0.01978), _EQ514),
    # --- Section 5.4: test signals ------------------------------------------------------------
    _claim("sec5_4.signals", "Section 5.4", "reference, input disturbance, noise",
           "r(t) = step(t), d(t) = sin(t), σ(t) uniform in ±1e-3", _SEC54),
    _number("sec5_4.noise_bound", "Section 5.4", "bound of the uniform measurement noise",
            "1e-3", "plant output units", _SEC54, exact=True),
    # --- Figures 5.9–5.11: disturbance responses and inverse systems --------------------------
    _claim("fig5_9.behaviour", "Section 5.4, Figure 5.9", "H∞ loop under d = sin t and noise",
           "oscillates: the controller cannot alleviate the disturbance",
           "As can be seen from the figure, when disturbances are active, the controller becomes "
           "incapable of alleviating it and this causes oscillations in the system response."),
    _claim("fig5_10.behaviour", "Section 5.4, Figure 5.10", "the NMP-DOB under the disturbances",
           "close to the nominal response",
           "the proposed DOB design used with the controller makes the system more robust "
           "against disturbances and provides a response close to the nominal system's response."),
    _claim("fig5_11.behaviour", "Section 5.4, Figure 5.11",
           "inverse systems from (5-13) and (5-14)", "(5-14) closer to the reference",
           "when the modified cost function given in (5-7) is used, the response of the inverse "
           "system is closer to the reference signal."),
    _claim("sec5_5.behaviour", "Section 5.5", "the NMP-DOB's effect on the disturbance",
           "the negative effect of the disturbance on the system response was eliminated",
           "According to the results, the restriction of DOB for NMP systems was removed and the "
           "negative effect of the disturbance on the system response was eliminated."),
    # --- Figures 7.5, 7.6: NMP-DOB and adaptive SP combined -----------------------------------
    _number("fig7_5.tau", "Section 7.3, Figures 7.5, 7.6", "input delay", "10", "s", _FIG75_TEXT,
            exact=True),
    _claim("fig7_5.signals", "Section 7.3", "reference and input disturbance",
           "r(t) = step(t), d = sin(t) injected into the control signal", _SEC73_SIGNALS),
    _claim("fig7_5.behaviour", "Section 7.4, Figure 7.5",
           "the adaptive SP alone under the delay and the disturbance",
           "adaptive SP design alone is not sufficient", _SEC74 + " " + _FIG75_CAPTION,
           note="read as: the adaptive SP case does not settle at the reference (ours: it "
                "diverges); the thesis states no number"),
    _claim("fig7_5.colors", "Section 7.3, Figure 7.5", "curve colours",
           "blue: with the adaptive SP, red: without it", _FIG75_CAPTION),
    _claim("fig7_6.behaviour", "Section 7.3, Figure 7.6",
           "NMP-DOB and adaptive SP combined, against the adaptive SP alone",
           "when both designs are used in combination, the system exhibits better tracking "
           "performance", _FIG75_TEXT + " " + _FIG76_CAPTION + " " + _SEC74,
           note="read as: the combined case is bounded where the adaptive SP alone is not, and "
                "tracks the step (ours: tracking = y within 2 % of the unit step at the end); "
                "no number is stated"),
    _claim("abstract.behaviour", "Abstract",
           "the NMP plant with delay and disturbance under the proposed methods",
           "the response is stable and resembles the nominal system behavior",
           "On the other hand, for non minimum phase and time delay systems, the response of the "
           "system is stable and it resembles the nominal system behavior with proposed time "
           "delay and disturbance estimation methods.",
           note="read as: the combined structure under d = sin t and τ = 10 s stays close to "
                "the undisturbed, undelayed response (ours: within 10 % of the step)"),
    _claim("fig7_6.colors", "Section 7.3, Figure 7.6", "curve colours",
           "blue: with the new control structure, red: without it", _FIG76_CAPTION),
)

#: Every thesis value, keyed by id (read-only).
THESIS_VALUES: Mapping[str, ThesisValue] = MappingProxyType({v.id: v for v in _ENTRIES})
if len(THESIS_VALUES) != len(_ENTRIES):  # a copy-paste slip would silently drop an entry
    raise RuntimeError("duplicate thesis value id in delaycomp.thesis_values")


def thesis_value(id: str) -> ThesisValue:
    """The entry ``id`` of :data:`THESIS_VALUES`.

    Raises
    ------
    KeyError
        Unknown id (the message lists the known ones).
    """
    try:
        return THESIS_VALUES[id]
    except KeyError:
        raise KeyError(f"unknown thesis value {id!r} (known: {', '.join(THESIS_VALUES)})") from None
