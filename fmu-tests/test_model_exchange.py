"""Model Exchange, run by importers' integrators: fmpy's CVode (variable step, root finding),
fmpy's forward Euler, and a fixed-step RK4 written here against fmpy's raw FMI 2.0 calls. The
references are the Co-Simulation interface of the same .fmu at its default step and at a fine
one (dt = 0.25 ms), which agrees with exact linear theory and an independent model elsewhere in
this suite."""

import numpy as np
import pytest
from conftest import RMS_NAMES, simulate, start_values

LAYOUTS = ["S0", "S1", "S2"]
FINE_DT = 0.00025
COUNTERS = ["stop_engagements", "tyre_liftoffs"]
SIGNALS = ["body_acc", "pitch_acc", "sws_front", "dtl_front", "strut_force_rear", "tyre_force_front"]


def fine_reference(fmu_path, md, values, stop=20.0, output=None):
    return simulate(fmu_path, md, dict(values, dt=FINE_DT), stop=stop, output=output)


def cvode(fmu_path, md, values, stop=20.0, output=None, rtol=1e-7):
    """fmpy's CVode; `rtol=None` is fmpy's default (1e-5)."""
    return simulate(
        fmu_path, md, values, stop=stop, output=output, fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol
    )


def on_grid(result, times):
    """The result at `times`: CVode's result has extra rows at events, with repeated times."""
    t = result["time"]
    keep = np.append(np.diff(t) > 0, True)
    return {n: np.interp(times, t[keep], result[n][keep]) for n in result.dtype.names}


def test_both_interfaces_are_declared_with_states_derivatives_and_event_indicators(fmu_path, model_description):
    from fmpy.validation import validate_fmu

    md = model_description
    assert validate_fmu(fmu_path) == []
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == "hpis"
    assert md.modelExchange.canGetAndSetFMUstate and md.modelExchange.canSerializeFMUstate
    assert md.numberOfEventIndicators == 10
    states = [d.variable.derivative for d in md.derivatives]
    assert [s.name for s in states] == [
        "z3", "theta", "zu1", "zu2", "z3_dot", "theta_dot", "zu1_dot", "zu2_dot", "u1", "u2",
        *[f"int_sq_{n[4:]}" for n in RMS_NAMES],
    ]
    for d in md.derivatives:
        assert d.variable.name == f"der({d.variable.derivative.name})"
        assert d.variable.causality == "local" and d.variable.variability == "continuous"


@pytest.mark.parametrize("layout", LAYOUTS)
def test_cvode_agrees_with_co_simulation_over_60_s(fmu_path, model_description, layout):
    """60 s on the class-B road: within 0.5 % at CVode's default tolerance, 0.1 % at a tight one."""
    values = {"layout": layout}
    cs = simulate(fmu_path, model_description, values, stop=60.0)
    for rtol, tol in [(None, 5e-3), (1e-7, 1e-3)]:
        me = cvode(fmu_path, model_description, values, stop=60.0, rtol=rtol)
        for n in RMS_NAMES:
            rel = me[n][-1] / cs[n][-1] - 1
            assert abs(rel) < tol, f"{layout} rtol {rtol} {n}: CVode {me[n][-1]}, Co-Simulation {cs[n][-1]} ({rel:+.2e})"


@pytest.mark.parametrize("layout", LAYOUTS)
def test_cvode_agrees_with_the_fine_reference_at_every_output_point(fmu_path, model_description, layout):
    out = RMS_NAMES + SIGNALS
    ref = fine_reference(fmu_path, model_description, {"layout": layout}, output=out)
    me = cvode(fmu_path, model_description, {"layout": layout}, output=out)
    at = on_grid(me, ref["time"])
    # Measured: the final RMS within 6.3e-5 (S1), at rtol = 1e-7.
    for n in RMS_NAMES:
        rel = at[n][-1] / ref[n][-1] - 1
        assert abs(rel) < 3e-4, f"{layout} {n}: CVode {at[n][-1]} against {ref[n][-1]} ({rel:+.2e})"
    # The running RMS from 0.5 s after t_settle = 2 s on, at every output point.
    late = ref["time"] >= 2.5
    for n in RMS_NAMES:
        rel = np.max(np.abs(at[n][late] / ref[n][late] - 1))
        assert rel < 2e-3, f"{layout} {n}: the running RMS is off by {rel:.2e}"
    # The signals themselves, against their own range.
    for n in SIGNALS:
        err = np.max(np.abs(at[n] - ref[n])) / np.ptp(ref[n])
        assert err < 1e-2, f"{layout} {n}: off by {err:.2e} of its range"


def test_forward_euler_converges_at_first_order(fmu_path, model_description):
    """fmpy's Euler steps at the output interval. Over 10 s (S2) every index's error against the
    fine reference halves with the step (first order), and at 0.1 ms it is within 1.5 %
    (measured over 20 s: 1.2 %, rms_dtl_rear)."""
    values = {"layout": "S2"}
    ref = fine_reference(fmu_path, model_description, values, stop=10.0)
    err = {}
    for h in (2e-4, 1e-4):
        r = simulate(fmu_path, model_description, values, stop=10.0, step=h, fmi_type="ModelExchange",
                     solver="Euler", step_size=h)
        err[h] = np.array([r[n][-1] / ref[n][-1] - 1 for n in RMS_NAMES])
    assert np.all(np.abs(err[1e-4]) < 1.5e-2), err[1e-4]
    ratio = err[1e-4] / err[2e-4]
    assert np.all((0.4 < ratio) & (ratio < 0.6)), f"not first order: {dict(zip(RMS_NAMES, ratio))}"


def test_tyre_damping_on_an_external_road_is_refused_in_model_exchange(fmu_path, model_description):
    """The road's rate is not an input in Model Exchange: refused, not run as another model."""
    from fmpy.fmi1 import FMICallException

    messages = []

    def logger(_env, _name, status, _category, message):
        messages.append((status, message.decode()))

    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):
        simulate(fmu_path, model_description, {"road_source": "external", "ct1": 300.0}, stop=1.0,
                 fmi_type="ModelExchange", logger=logger)
    assert any(s == 3 and m.startswith("fmi2ExitInitializationMode: ct1 = 300") and "Model Exchange" in m
               for s, m in messages), messages


def test_model_exchange_and_co_simulation_instances_coexist(fmu_path, model_description):
    """One process, one loaded library: an ME instance (the RK4 master below) and a CS instance
    advanced in turns give exactly what each gives alone."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = model_description
    alone_me, _ = Rk4Master(fmu_path, md, {"layout": "S2"}).run_and_free(6.0, 1e-3, RMS_NAMES)
    alone_cs = simulate(fmu_path, md, {"layout": "S2"}, stop=6.0, step=0.01)
    me = Rk4Master(fmu_path, md, {"layout": "S2"})
    cs = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_path), modelIdentifier="hpis", instanceName="cs")
    cs.instantiate()
    cs.setupExperiment(startTime=0.0)
    cs.enterInitializationMode()
    cs.setInteger([me.vr["layout"]], [3])
    cs.exitInitializationMode()
    rows = []
    for k in range(600):
        cs.doStep(k * 0.01, 0.01)
        rows, _ = me.run(0.01 * (k + 1), 1e-3, RMS_NAMES, rows)
    got_cs = cs.getReal([me.vr[n] for n in RMS_NAMES])
    cs.terminate()
    cs.freeInstance()
    me.free()
    assert list(rows[-1]) == list(alone_me[-1])
    assert got_cs == [alone_cs[n][-1] for n in RMS_NAMES]


def test_the_rms_integrals_start_at_the_settle_time_event(fmu_path, model_description):
    me = cvode(fmu_path, model_description, {"layout": "S2", "t_settle": 1.25}, stop=3.0, output=RMS_NAMES)
    t = me["time"]
    # The time event is hit exactly (fmpy records a row there), nothing accumulates before it.
    assert np.any(t == 1.25), "no output row at the time event t_settle"
    for n in RMS_NAMES:
        assert np.all(me[n][t <= 1.25] == 0.0), n
        assert np.all(me[n][t >= 1.3] > 0.0), n


@pytest.mark.parametrize("layout", ["S0", "S2"])
def test_stops_and_lift_offs_are_located_and_counted(fmu_path, model_description, layout):
    """Class E at 20 m/s: about 70-90 stop engagements and 120-160 lift-offs in 20 s. The event
    indicators let CVode stop at each kink of the force laws; the counters are discrete states."""
    values = {"layout": layout, "road_class": "E", "speed": 20.0}
    out = RMS_NAMES + COUNTERS
    ref = fine_reference(fmu_path, model_description, values, output=out)
    me = cvode(fmu_path, model_description, values, output=out)
    for n in COUNTERS:
        assert ref[n][-1] > 40, f"the road is too gentle to test {n}"
        assert abs(int(me[n][-1]) - int(ref[n][-1])) <= max(2, 0.02 * ref[n][-1]), (
            f"{layout} {n}: CVode counts {me[n][-1]}, the reference {ref[n][-1]}"
        )
    # Measured: within 7e-4 (S0, sws_rear).
    for n in RMS_NAMES:
        rel = me[n][-1] / ref[n][-1] - 1
        assert abs(rel) < 2e-3, f"{layout} {n}: {rel:+.2e}"


def sine_road(t):
    z = lambda t: 0.01 * np.sin(2 * np.pi * 1.1 * t) + 0.004 * np.sin(2 * np.pi * 3.7 * t + 0.5)  # noqa: E731
    return z(t), z(t - 0.36)


def test_the_external_road_is_read_as_a_continuous_input(fmu_path, model_description):
    """fmpy sets continuous inputs at every right-hand-side evaluation in Model Exchange; the
    reference gets the same road at 0.25 ms communication steps, held over each."""
    tt = np.arange(0.0, 10.0 + 1e-9, 1e-4)
    front, rear = sine_road(tt)
    signal = np.array(list(zip(tt, front, rear)), dtype=[("time", float), ("zr_front", float), ("zr_rear", float)])
    values = {"layout": "S1", "road_source": "external"}
    out = RMS_NAMES + ["road_front"]
    ref = simulate(fmu_path, model_description, dict(values, dt=FINE_DT), stop=10.0, step=FINE_DT, output=out, input=signal)
    me = simulate(
        fmu_path, model_description, values, stop=10.0, output=out, input=signal,
        fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-7,
    )
    # What the FMU sees is fmpy's linear interpolation of the 0.1 ms samples.
    assert np.max(np.abs(me["road_front"] - sine_road(me["time"])[0])) < 1e-7
    at = on_grid(me, ref["time"])
    for n in RMS_NAMES:
        rel = at[n][-1] / ref[n][-1] - 1
        assert abs(rel) < 2e-3, f"{n}: {rel:+.2e}"


class Rk4Master:
    """A fixed-step RK4 importer of the Model Exchange interface, on fmpy's raw FMI 2.0 calls:
    it steps to every time event, runs the event iteration whenever the FMU asks, and checks
    the event indicators' signs after each step."""

    def __init__(self, fmu_path, md, values):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Model

        self.md = md
        self.dir = extract(fmu_path)
        self.fmu = FMU2Model(
            guid=md.guid, unzipDirectory=self.dir, modelIdentifier=md.modelExchange.modelIdentifier, instanceName="rk4"
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu.enterInitializationMode()
        for k, v in start_values(md, values).items():
            var = next(x for x in md.modelVariables if x.name == k)
            if var.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([var.valueReference], [int(v)])
            else:
                self.fmu.setReal([var.valueReference], [float(v)])
        self.fmu.exitInitializationMode()
        self.nx = len(md.derivatives)
        self.next_time_event = self.event_iteration()
        self.fmu.enterContinuousTimeMode()
        self.t = 0.0

    def event_iteration(self):
        """The event iteration; the next time event, if any."""
        while True:
            needed, _terminate, _nominals, _values, defined, t_next = self.fmu.newDiscreteStates()
            if not needed:
                return t_next if defined else None

    def vector(self, call, n):
        from ctypes import POINTER, c_double

        out = np.zeros(n)
        call(out.ctypes.data_as(POINTER(c_double)), n)
        return out

    def states(self):
        return self.vector(self.fmu.getContinuousStates, self.nx)

    def set(self, t, x):
        from ctypes import POINTER, c_double

        x = np.ascontiguousarray(x)
        self.fmu.setTime(t)
        self.fmu.setContinuousStates(x.ctypes.data_as(POINTER(c_double)), self.nx)

    def f(self, t, x):
        self.set(t, x)
        return self.vector(self.fmu.getDerivatives, self.nx)

    def indicators(self):
        return self.vector(self.fmu.getEventIndicators, self.md.numberOfEventIndicators)

    def run(self, stop, h, names, rows=None):
        """RK4 on the grid k*h (cut at time events) up to `stop`, appending to `rows`; an event is
        handled at the end of the step where the FMU asks for it or an event indicator changed
        sign."""
        x = self.states()
        z = self.indicators()
        rows = [] if rows is None else list(rows)
        k, events = int(round(self.t / h)), 0
        while self.t < stop - 1e-12:
            grid = (k + 1) * h
            t_next = grid if grid <= stop + 1e-12 else stop
            if self.next_time_event is not None and self.next_time_event < t_next - 1e-12:
                t_next = self.next_time_event
            dt = t_next - self.t
            k1 = self.f(self.t, x)
            k2 = self.f(self.t + dt / 2, x + dt / 2 * k1)
            k3 = self.f(self.t + dt / 2, x + dt / 2 * k2)
            k4 = self.f(t_next, x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            self.t = t_next
            if abs(t_next - (k + 1) * h) < 1e-12:
                k += 1
            self.set(self.t, x)
            enter, _terminate = self.fmu.completedIntegratorStep()
            z_new = self.indicators()
            crossed = np.any(np.signbit(z_new) != np.signbit(z))
            time_event = self.next_time_event is not None and self.t >= self.next_time_event - 1e-12
            if enter or crossed or time_event:
                events += 1
                self.fmu.enterEventMode()
                self.next_time_event = self.event_iteration()
                self.fmu.enterContinuousTimeMode()
                x = self.states()
                z_new = self.indicators()
            z = z_new
            rows.append([self.t, *self.fmu.getReal([self.vr[n] for n in names])])
        return np.array(rows), events

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()

    def run_and_free(self, stop, h, names):
        try:
            return self.run(stop, h, names)
        finally:
            self.free()


@pytest.mark.parametrize("layout", LAYOUTS)
def test_a_fixed_step_rk4_importer_agrees_with_the_fine_reference(fmu_path, model_description, layout):
    """An independent integrator of the same right-hand side: RK4 at h = 1 ms through
    fmi2GetDerivatives converges to the fine Co-Simulation run (RK4 with exact road integrals)."""
    master = Rk4Master(fmu_path, model_description, {"layout": layout})
    rows, events = master.run(20.0, 1e-3, RMS_NAMES)
    master.free()
    assert events >= 1, "the time event at t_settle was not handled"
    # Measured: within 2.7e-4 (S2, dtl_front): RK4 samples the road's kinks at its stages.
    ref = fine_reference(fmu_path, model_description, {"layout": layout}, output=RMS_NAMES)
    for j, n in enumerate(RMS_NAMES):
        rel = rows[-1, 1 + j] / ref[n][-1] - 1
        assert abs(rel) < 1e-3, f"{layout} {n}: RK4 through ME {rows[-1, 1 + j]}, the reference {ref[n][-1]} ({rel:+.2e})"
