# ruff: noqa: E501 - a table of test data
"""Write the malformed-scenario corpus (tests/corpus/scenarios/*.toml) used by
tests/test_reliability.py: ``python tests/corpus/make_corpus.py``.

Each file starts with ``# expect: FRAGMENT`` — the fragment that `asv-jsbsim check` and `run`
must print (exit 2, no traceback). Every case is a change to a small valid base scenario.
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent / "scenarios"
BASE = 'name = "corpus"\nduration_s = 0.2\n'

#: (slug, expected fragment, TOML text after the base; "{}" = replace the base entirely)
CASES: list[tuple[str, str, str]] = [
    # -- TOML syntax -------------------------------------------------------------------------
    ("toml_unclosed_string", "not valid TOML", 'description = "open\n'),
    ("toml_bad_key", "not valid TOML", "dura tion = 3\n"),
    ("toml_duplicate_key", "not valid TOML", "duration_s = 3\n"),
    ("toml_missing_value", "not valid TOML", "sample_period_s =\n"),
    ("toml_bare_word", "not valid TOML", "sample_period_s = fast\n"),
    ("toml_table_twice", "not valid TOML", "[plant]\n[plant]\n"),
    ("toml_deep_array", "nested", "x = " + "[" * 200 + "]" * 200 + "\n"),
    ("toml_deep_inline", "nested", "x = " + "{a = " * 60 + "1" + "}" * 60 + "\n"),
    ("toml_deep_dotted", "levels deep", "x" + ".y" * 400 + " = 1\n"),
    ("toml_deep_tables", "levels deep", "[" + ".".join(["t"] * 50) + "]\n"),
    # -- types (strict: no coercion) ---------------------------------------------------------
    ("type_duration_bool", "duration_s", "{}name = 'corpus'\nduration_s = true\n"),
    ("type_duration_string", "duration_s", "{}name = 'corpus'\nduration_s = '4.0'\n"),
    ("type_figures_string", "outputs.figures", "[outputs]\nfigures = 'yes'\n"),
    ("type_runs_float", "monte_carlo.runs", "[monte_carlo]\nruns = 1.5\n"),
    ("type_seed_negative", "monte_carlo.seed", "[monte_carlo]\nseed = -1\n"),
    ("type_name_number", "name", "{}name = 3\n"),
    ("type_controllers_list", "controllers", "controllers = []\n"),
    ("type_command_string", "command", "command = 'step'\n"),
    ("type_plant_number", "plant", "plant = 1\n"),
    ("type_events_table", "events", "events = {}\n"),
    ("type_perturbations_list", "perturbations", "perturbations = [1]\n"),
    ("type_sample_period_list", "sample_period_s", "sample_period_s = [0.001]\n"),
    ("type_speed_hold_int", "plant.speed_hold", "[plant]\nspeed_hold = 1\n"),
    ("type_kind_number", "plant.kind", "[plant]\nkind = 3\n"),
    ("type_sigma_string", "sigma", "[monte_carlo.dispersions]\nm0_scale = { sigma = 'x' }\n"),
    ("type_delay_float", "sensor.delay_samples", "[sensor]\ndelay_samples = 2.5\n"),
    ("type_amplitude_bool", "amplitude_deg", "[command]\nkind = 'step'\namplitude_deg = true\n"),
    ("type_mach_range_strings", "mach_range", "[envelope]\nmach_range = ['1', '2']\n"),
    ("type_date", "duration_s", "{}name = 'corpus'\nduration_s = 2020-01-01\n"),
    ("type_top_level_array", "name", "{}[[name]]\nx = 1\n"),
    # -- field bounds ------------------------------------------------------------------------
    ("bound_duration_zero", "duration_s", "{}name = 'corpus'\nduration_s = 0.0\n"),
    ("bound_duration_negative", "duration_s", "{}name = 'corpus'\nduration_s = -1.0\n"),
    ("bound_duration_huge", "duration_s", "{}name = 'corpus'\nduration_s = 1e9\n"),
    ("bound_sample_zero", "sample_period_s", "sample_period_s = 0.0\n"),
    ("bound_sample_one", "sample_period_s", "sample_period_s = 1.0\n"),
    ("bound_altitude_30km", "plant.altitude_m", "[plant]\naltitude_m = 30000.0\n"),
    ("bound_altitude_negative", "plant.altitude_m", "[plant]\naltitude_m = -5.0\n"),
    ("bound_speed_slow", "plant.speed_mps", "[plant]\nspeed_mps = 10.0\n"),
    ("bound_speed_huge", "plant.speed_mps", "[plant]\nspeed_mps = 1e6\n"),
    ("bound_jsbsim_dt_tiny", "plant.jsbsim_dt_s", "[plant]\njsbsim_dt_s = 1e-8\n"),
    ("bound_elevator_limit", "plant.elevator_limit_deg",
     "[plant]\nactuator = 'aircraft'\nelevator_limit_deg = 90.0\n"),
    ("bound_noise_huge", "sensor.noise_std_deg", "[sensor]\nnoise_std_deg = 1e300\n"),
    ("bound_bias_huge", "sensor.bias_deg", "[sensor]\nbias_deg = 1e300\n"),
    ("bound_quantum_negative", "sensor.quantum_deg", "[sensor]\nquantum_deg = -0.1\n"),
    ("bound_amplitude_huge", "amplitude_deg", "[command]\nkind = 'step'\namplitude_deg = 1e300\n"),
    ("bound_doublet_width_zero", "width_s", "[command]\nkind = 'doublet'\nwidth_s = 0.0\n"),
    ("bound_sine_frequency", "frequency_hz", "[command]\nkind = 'sine'\nfrequency_hz = 1e9\n"),
    ("bound_ramp_rate", "rate_deg_s", "[command]\nkind = 'ramp'\nrate_deg_s = 1e300\n"),
    ("bound_omega_o_huge", "omega_o", "[controllers.c]\nkind = 'ladrc'\nomega_o = 1e300\n"),
    ("bound_omega_c_huge", "omega_c", "[controllers.c]\nkind = 'ladrc'\nomega_c = 1e200\n"),
    ("bound_omega_c_zero", "omega_c", "[controllers.c]\nkind = 'ladrc'\nomega_c = 0.0\n"),
    ("bound_rho0_negative", "rho0", "[controllers.c]\nkind = 'ladrc_ppc'\nrho0 = -1.0\n"),
    ("bound_kappa_zero", "kappa", "[controllers.c]\nkind = 'ladrc_ppc'\nkappa = 0.0\n"),
    ("bound_clamp_margin", "clamp_margin", "[controllers.c]\nkind = 'ladrc_ppc'\nclamp_margin = 0.9\n"),
    ("bound_delay_huge", "sensor.delay_samples", "[sensor]\ndelay_samples = 1000000\n"),
    ("bound_substeps_zero", "plant.substeps", "[plant]\nsubsteps = 0\n"),
    ("bound_runs_zero", "monte_carlo.runs", "[monte_carlo]\nruns = 0\n"),
    ("bound_runs_huge", "monte_carlo.runs", "[monte_carlo]\nruns = 1000000000\n"),
    ("bound_envelope_theta_zero", "envelope.max_abs_theta_deg", "[envelope]\nmax_abs_theta_deg = 0.0\n"),
    ("bound_event_time_negative", "events.0.t_s",
     "[[events]]\nt_s = -1.0\nset = 'rho_scale'\nvalue = 1.0\n"),
    ("bound_event_value_huge", "events.0.value",
     "[[events]]\nt_s = 0.1\nset = 'qdot_disturbance_deg_s2'\nvalue = 1e300\n"),
    ("bound_seed_negative", "sensor.seed", "[sensor]\nseed = -3\n"),
    ("bound_dispersion_mean_huge", "mean", "[monte_carlo.dispersions]\nm0_scale = { mean = 1e300 }\n"),
    ("bound_piecewise_value", "values_deg",
     "[command]\nkind = 'piecewise'\ntimes_s = [0.0]\nvalues_deg = [1e9]\n"),
    # -- across fields, physics and the aircraft ---------------------------------------------
    ("sem_duration_below_sample", "shorter than one sample",
     "{}name = 'corpus'\nduration_s = 0.0004\n"),
    ("sem_samples_too_many", "samples exceed",
     "{}name = 'corpus'\nduration_s = 600.0\nsample_period_s = 0.00001\n"),
    ("sem_dt_not_divisor", "must divide", "[plant]\njsbsim_dt_s = 0.0003\n"),
    ("sem_dt_above_h", "must divide", "[plant]\njsbsim_dt_s = 0.002\n"),
    ("sem_euler_unstable", "forward-Euler LESO is unstable",
     "[controllers.c]\nkind = 'ladrc'\nleso = 'euler'\nomega_o = 3000.0\n"),
    ("sem_aircraft_missing", "aircraft 'nonexistent' not found",
     "[plant]\naircraft = 'nonexistent'\n"),
    ("sem_aircraft_path", "plant.aircraft", "[plant]\naircraft = '../x'\n"),
    ("sem_aircraft_absolute", "plant.aircraft", "[plant]\naircraft = '/etc'\n"),
    ("sem_name_dotdot", "name", "{}name = '../../../x/y'\n"),
    ("sem_name_absolute", "name", "{}name = '/x/y'\n"),
    ("sem_name_control_chars", "name", '{}name = "evil\\u001b[31m"\n'),
    ("sem_name_space", "name", "{}name = 'has space'\n"),
    ("sem_name_empty", "name", "{}name = ''\n"),
    ("sem_name_missing", "name", "{}duration_s = 1.0\n"),
    ("sem_description_long", "description", "description = '" + "x" * 5000 + "'\n"),
    ("sem_event_after_end", "is not before duration_s",
     "[[events]]\nt_s = 5.0\nset = 'rho_scale'\nvalue = 1.0\n"),
    ("sem_event_jz_zero", "events.0.value",
     "[[events]]\nt_s = 0.1\nset = 'jz_scale'\nvalue = 0.0\n"),
    ("sem_event_rho_negative", "events.0.value",
     "[[events]]\nt_s = 0.1\nset = 'rho_scale'\nvalue = -1.0\n"),
    ("sem_event_unknown", "events.0.set",
     "[[events]]\nt_s = 0.1\nset = 'wind'\nvalue = 1.0\n"),
    ("sem_perturbation_jz_zero", "perturbations.jz_scale", "[perturbations]\njz_scale = 0.0\n"),
    ("sem_perturbation_rho_negative", "perturbations.rho_scale",
     "[perturbations]\nrho_scale = -2.0\n"),
    ("sem_perturbation_unknown", "perturbations", "[perturbations]\nfoo = 1.0\n"),
    ("sem_perturbation_gust_huge", "perturbations.gust_vertical_mps",
     "[perturbations]\ngust_vertical_mps = 1e4\n"),
    ("sem_funnel_initial_error", "not inside the funnel",
     "[command]\nkind = 'step'\namplitude_deg = 2.0\n[controllers.c]\nkind = 'ladrc_ppc'\n"),
    ("sem_funnel_with_bias", "not inside the funnel",
     "[sensor]\nbias_deg = -1.0\n[controllers.c]\nkind = 'ladrc_ppc'\n"),
    ("sem_funnel_rho_order", "rho0 > rho_inf",
     "[controllers.c]\nkind = 'ladrc_ppc'\nrho0 = 0.01\nrho_inf = 0.05\n"),
    ("sem_yield_lambda", "yield_lambda",
     "[controllers.c]\nkind = 'ladrc_ppc'\nclamp_margin = 0.2\nyield_lambda = 0.9\n"),
    ("sem_ramp_order", "end_s must be after", "[command]\nkind = 'ramp'\nstart_s = 2.0\nend_s = 1.0\n"),
    ("sem_ramp_too_far", "beyond", "[command]\nkind = 'ramp'\nrate_deg_s = 500.0\nend_s = 10.0\n"),
    ("sem_piecewise_unsorted", "strictly increasing",
     "[command]\nkind = 'piecewise'\ntimes_s = [1.0, 0.5]\nvalues_deg = [0.1, 0.2]\n"),
    ("sem_piecewise_lengths", "same length",
     "[command]\nkind = 'piecewise'\ntimes_s = [0.0, 0.5]\nvalues_deg = [0.1]\n"),
    ("sem_command_unknown_kind", "command", "[command]\nkind = 'square'\n"),
    ("sem_dispersion_uniform_open", "uniform dispersion needs",
     "[monte_carlo.dispersions]\nm0_scale = { dist = 'uniform' }\n"),
    ("sem_dispersion_bounds_order", "low must be below high",
     "[monte_carlo.dispersions]\nm0_scale = { low = 2.0, high = 1.0 }\n"),
    ("sem_dispersion_jz_unbounded", "monte_carlo.dispersions.jz_scale",
     "[monte_carlo.dispersions]\njz_scale = { mean = 1.0, sigma = 0.5 }\n"),
    ("sem_dispersion_rho_uniform_zero", "monte_carlo.dispersions.rho_scale",
     "[monte_carlo.dispersions]\nrho_scale = { dist = 'uniform', low = 0.0, high = 1.0 }\n"),
    ("sem_dispersion_unknown", "monte_carlo.dispersions",
     "[monte_carlo.dispersions]\nwind = { sigma = 1.0 }\n"),
    ("sem_untrimmable_slow_high", "cannot trim",
     "[plant]\nkind = 'jsbsim'\naltitude_m = 19000.0\nspeed_mps = 55.0\n"),
    ("sem_untrimmable_fast_low", "cannot trim",
     "[plant]\nkind = 'jsbsim'\naltitude_m = 500.0\nspeed_mps = 3000.0\n"),
    ("sem_untrimmable_trim_op", "cannot trim",
     "[plant]\noperating_point = 'trim'\naltitude_m = 19000.0\nspeed_mps = 60.0\n"),
    ("sem_controller_reserved", "reserved",
     "[controllers.provenance]\nkind = 'ladrc'\n"),
    ("sem_controller_uppercase", "controllers", "[controllers.LADRC]\nkind = 'ladrc'\n"),
    ("sem_controller_kind_missing", "kind", "[controllers.c]\nomega_o = 40.0\n"),
    ("sem_controller_kind_unknown", "kind", "[controllers.c]\nkind = 'pid'\n"),
    ("sem_controllers_too_many", "controllers",
     "".join(f"[controllers.c{i}]\nkind = 'ladrc'\n" for i in range(21))),
    ("sem_unknown_key", "duration_s_typo", "duration_s_typo = 3\n"),
    ("sem_unknown_section", "extra", "[extra]\na = 1\n"),
    ("sem_override_ideal", "need actuator = 'aircraft'", "[plant]\nelevator_limit_deg = 5.0\n"),
    ("sem_mach_range_reversed", "mach_range", "[envelope]\nmach_range = [4.0, 2.0]\n"),
    ("sem_mach_range_short", "mach_range", "[envelope]\nmach_range = [4.0]\n"),
    ("sem_altitude_range_long", "altitude_range_m",
     "[envelope]\naltitude_range_m = [0.0, 1.0, 2.0]\n"),
    ("sem_too_many_events", "events",
     "".join("[[events]]\nt_s = 0.1\nset = 'rho_scale'\nvalue = 1.0\n" for _ in range(1001))),
    ("sem_piecewise_too_long", "times_s",
     "[command]\nkind = 'piecewise'\ntimes_s = [" + ", ".join(f"{i * 0.01:.2f}" for i in range(10001))
     + "]\nvalues_deg = [" + ", ".join("0.0" for _ in range(10001)) + "]\n"),
]


def main() -> None:
    HERE.mkdir(parents=True, exist_ok=True)
    for f in HERE.glob("*.toml"):
        f.unlink()
    for i, (slug, fragment, text) in enumerate(CASES):
        body = text[2:] if text.startswith("{}") else BASE + text
        (HERE / f"{i:03d}_{slug}.toml").write_text(f"# expect: {fragment}\n{body}",
                                                    encoding="utf-8")
    print(f"wrote {len(CASES)} files to {HERE}")


if __name__ == "__main__":
    main()
