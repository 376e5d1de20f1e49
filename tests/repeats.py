"""Default-run tests that only repeat what a faster default test already shows, run with
`-m slow` (CI runs them): the default run's CPU budget (README, Tests).

Each entry is a node id (or a prefix of parametrised ids) and the default test that covers the
same ground.
"""

REPEATS = {
    # parametrisations: one case stays in the default run
    "test_arm_batch.py::test_arm_lockstep_is_bit_identical_to_single_runs[2]": "the same test at 1 thread",
    "test_batch.py::test_batch_is_bit_identical_to_single_runs[2]": "the same test at 1 thread",
    "test_cli.py::test_bad_input_exits_2_with_one_line[actuator.delay_s": "its plant.rotor.inertia case",
    "test_cli.py::test_bad_input_exits_2_with_one_line[plant.link.colour": "its plant.rotor.inertia case",
    "test_observer_laws.py::test_an_observer_law_switched_off_is_the_no_jtf_run_bit_for_bit[pid_kalman": "its pid_dob case",
    "test_observer_laws.py::test_lockstep_runs_equal_single_runs[pid_dob]": "its pid_kalman case",
    "test_outputs.py::test_overwrite_refuses_a_result_directory_holding_other_entries[dangling": "its directory case",
    "test_outputs.py::test_overwrite_refuses_a_result_directory_holding_other_entries[empty": "its directory case",
    "test_outputs.py::test_overwrite_refuses_a_result_directory_holding_other_entries[link]": "its directory case",
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install -e .]": "the [test] line",
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install .]": "the [test] line",
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install -e \".[video]\"]": "the [test] line",
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install -e \".[data]\"]": "the [test] line",
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install -e \".[docs]\"]": "the [test] line",
    # pip --no-deps resolves no extra: every extra's line is the [test] line's check of the project
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install -e \".[dask]\"]": "the [test] line",
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install -e \".[robots]\"]": "the [test] line",
    "test_readme.py::test_each_install_line_of_the_docs_resolves_from_the_checkout[pip install -e \".[fast]\"]": "the [test] line",
    "test_frequency.py::test_matches_point_by_point_on_every_shipped_design[arm2_vertical": "the arm2_horizontal design",
    "test_frequency.py::test_matches_point_by_point_on_every_shipped_design[dynamic_load_0.7": "the 1.9 kg m^2 design (the same problem at another load)",
    "test_frequency.py::test_closed_loop_norm_agrees_with_point_by_point[dynamic_load_0.7": "the 1.9 kg m^2 design (the same problem at another load)",
    "test_frequency.py::test_matches_point_by_point_on_every_shipped_design[friction": "the dynamic-load designs",
    "test_frequency.py::test_matches_point_by_point_on_every_shipped_design[ramp": "the dynamic-load designs",
    "test_frequency.py::test_matches_point_by_point_on_every_shipped_design[ripple": "the dynamic-load designs",
    "test_frequency.py::test_closed_loop_norm_agrees_with_point_by_point[arm2_vertical": "the arm2_horizontal design",
    "test_frequency.py::test_closed_loop_norm_agrees_with_point_by_point[friction": "the dynamic-load designs",
    "test_frequency.py::test_closed_loop_norm_agrees_with_point_by_point[ramp": "the dynamic-load designs",
    "test_frequency.py::test_hinfsyn_entry_gives_control_hinfsyn_bit_for_bit[arm2": "the dynamic-load designs",
    "test_frequency.py::test_hinfsyn_entry_gives_control_hinfsyn_bit_for_bit[dynamic_load_0.7": "the 1.9 kg m^2 design",
    # smoke runs: one scenario of each family stays (the others differ only in their numbers)
    "test_cli.py::test_every_scenario_smoke_runs[dynamic_load_0.7": "dynamic_load_1.9_unity",
    "test_cli.py::test_every_scenario_smoke_runs[dynamic_load_1.9_none]": "dynamic_load_1.9_unity",
    "test_cli.py::test_every_scenario_smoke_runs[dynamic_load_1.9_hinf]": "dynamic_load_1.9_unity",
    "test_cli.py::test_every_scenario_smoke_runs[friction_hinf]": "friction_none",
    "test_cli.py::test_every_scenario_smoke_runs[friction_unity]": "friction_none",
    "test_cli.py::test_every_scenario_smoke_runs[ramp_disturbance_none]": "ramp_disturbance_hinf",
    "test_cli.py::test_every_scenario_smoke_runs[ramp_disturbance_unity]": "ramp_disturbance_hinf",
    "test_cli.py::test_every_scenario_smoke_runs[ripple_none]": "ripple_hinf",
    "test_cli.py::test_every_scenario_smoke_runs[ripple_unity]": "ripple_hinf",
    "test_cli.py::test_every_scenario_smoke_runs[arm2_vertical_none]": "arm2_horizontal_hinf",
    # whole tests another default test covers
    "test_arm_sweep.py::test_an_arm_sweep_gives_the_same_table_through_each_executor": "test_sweep.py's executors test",
    "test_arm_visual.py::test_arm_frames_show_the_elbow_and_nothing_else_changes_them": "test_render_writes_a_video_of_an_arm_run_directory",
    "test_arm_visual.py::test_the_arm_comparison_video_puts_the_runs_side_by_side": "test_visual.py's reproduction video",
    "test_design_cache.py::test_a_dask_sweep_of_8_hinf_cases_designs_q_once": "test_sweep_designs.py's worker processes",
    "test_examples.py::test_example_runs[01_compare_feedback]": "test_readme.py's Python examples",
    "test_experiment_command.py::test_an_experiment_writes_its_section_and_only_its_claims": "test_reproduce.py's quick run",
    "test_newcomer.py::test_a_local_cluster_prints_no_third_party_warnings": "test_sweep.py's local cluster",
    "test_newcomer.py::test_the_sweep_summary_counts_probe_runs_apart_from_cases": "test_sweep.py's summary",
    "test_outputs.py::test_an_empty_directory_is_kept_with_its_mode_and_group": "test_an_empty_working_directory_is_written_in_place",
    "test_reproduce.py::test_the_claims_table_can_fail_and_the_old_pid_form_returns": "test_the_claims_are_computed_from_the_summary",
    "test_reproduce.py::test_the_low_frequency_lambda_was_the_reference_leaking_and_is_gone_without_it": "test_no_coherent_lambda_bin_below_2_hz_is_the_reference_sine",
    "test_startup.py::test_a_cached_hinf_design_needs_no_python_control": "test_a_unity_run_without_plots_imports_nothing_heavy",
    "test_startup.py::test_a_sweep_without_a_scheduler_needs_no_dask": "test_a_unity_run_without_plots_imports_nothing_heavy",
    "test_visual.py::test_payload_radius_changes_the_picture": "test_frames_are_lit_and_the_rotor_marker_moves",
    "test_visual.py::test_view_with_a_display_nobody_serves_exits_2_with_one_line": "test_view_without_a_display_exits_2_with_one_line",
    "test_worked_examples.py::test_adding_a_plant_effect": "test_adding_a_control_law (same copy-patch-run machinery)",
    "test_worked_examples.py::test_adding_an_experiment": "test_adding_a_control_law (same copy-patch-run machinery)",
    "test_hostile_video.py": "test_visual.py's render tests (its fixture renders a video)",
}


def is_repeat(nodeid: str) -> bool:
    """Whether a collected test (node id relative to the rootdir) is listed above."""
    name = nodeid.removeprefix("tests/")
    return any(name.startswith(entry) for entry in REPEATS)
