# Every example task runs as a test, followed by checks of its outcome.
find_program(SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SYSTEM_PYTHON)
  find_program(SYSTEM_PYTHON python3 REQUIRED)
endif()
set(CHECKS ${PROJECT_SOURCE_DIR}/tests/examples)
set(SCENE_SPOTS --plane a:xa:ya:h_a:alpha_a:beta_a --barrel b:xb:alphab:xu_b:yu_b:0.285)

# itasc_example(NAME [LABELS l] [RUN_ARGS ...] CHECKS <check command>; <check command>; ...)
function(itasc_example name)
  cmake_parse_arguments(E "" "LABELS" "RUN_ARGS" ${ARGN})
  set(out ${PROJECT_BINARY_DIR}/examples/${name})
  add_test(NAME example.${name}.run
           COMMAND itasc_cli run ${PROJECT_SOURCE_DIR}/examples/${name}.yaml --out ${out} --quiet ${E_RUN_ARGS})
  set_tests_properties(example.${name}.run PROPERTIES FIXTURES_SETUP ${name} LABELS "example;${E_LABELS}")
endfunction()


macro(check name what)
  set(_out ${PROJECT_BINARY_DIR}/examples/${name})
  add_test(NAME example.${name}.${what} COMMAND ${SYSTEM_PYTHON} ${ARGN})
  set_tests_properties(example.${name}.${what} PROPERTIES FIXTURES_REQUIRED ${name} LABELS example
                       WORKING_DIRECTORY ${_out})
endmacro()

# --- issue: task specification (known geometry) -------------------------------------------
itasc_example(laser_tracing_known)
check(laser_tracing_known spots ${CHECKS}/check_spots.py . --after 1 --max-rms 1e-4 ${SCENE_SPOTS})
check(laser_tracing_known summary ${CHECKS}/check_summary.py . status_counts.failed==0 status_counts.damped==0)

itasc_example(laser_tracing_secondary)
check(laser_tracing_secondary spots ${CHECKS}/check_spots.py . --after 1 --max-rms 1e-4 ${SCENE_SPOTS})
check(laser_tracing_secondary summary ${CHECKS}/check_summary.py . status_counts.failed==0
      tracking.perp_phi.rms_after_transient<=1e-6 tracking.perp_theta.rms_after_transient<=1e-6)

itasc_example(laser_tracing_weighted)
check(laser_tracing_weighted summary ${CHECKS}/check_summary.py . status_counts.failed==0
      tracking.xa.rms_after_transient<=2e-3 tracking.ya.rms_after_transient<=1e-2)

itasc_example(laser_tracing_iiwa)
check(laser_tracing_iiwa spots ${CHECKS}/check_spots.py . --after 1 --max-rms 1e-4 ${SCENE_SPOTS})
check(laser_tracing_iiwa summary ${CHECKS}/check_summary.py . status_counts.failed==0 status_counts.damped==0)

# --- issue: estimation of geometric uncertainty ---------------------------------------------
set(PLANE_ANGLES --angles alpha_a,beta_a)
itasc_example(fig3_plane_barrel)
check(fig3_plane_barrel estimates ${CHECKS}/check_estimates.py . --from 8 --length-tol 2e-3 --angle-tol-deg 0.3 ${PLANE_ANGLES})
check(fig3_plane_barrel spots ${CHECKS}/check_spots.py . --after 8 --before 16 --max-rms 5e-4 ${SCENE_SPOTS})
check(fig3_plane_barrel summary ${CHECKS}/check_summary.py . status_counts.failed==0 measurements.updates_rejected==0)

# The default estimator from 3x the paper's initial errors (docs/estimation.md "Defaults from
# the study"; 1000 runs there): seeds 1..20 of that study, a regression check (deterministic:
# the same seeds give the same runs), not a rate. Label statistical (left out of the sanitizer stage).
add_test(NAME example.fig3_plane_barrel.batch_prior_x3
         COMMAND ${SYSTEM_PYTHON} ${CHECKS}/check_batch.py $<TARGET_FILE:itasc_cli> ${PROJECT_SOURCE_DIR}/examples/fig3_plane_barrel.yaml
                 ${PROJECT_BINARY_DIR}/examples/fig3_plane_barrel_batch_x3 --runs 20 --seed 1 --prior-scale 3 --jobs 1
                 -- "success_rate>=0.95" "ended_held_rate<=0")
set_tests_properties(example.fig3_plane_barrel.batch_prior_x3 PROPERTIES LABELS "example;statistical")

# The same task with the paper's own estimator, the fading EKF (the README's main job before
# the study's defaults): the same expectations.
itasc_example(fig3_plane_barrel_paper_ekf)
check(fig3_plane_barrel_paper_ekf estimates ${CHECKS}/check_estimates.py . --from 8 --length-tol 2e-3 --angle-tol-deg 0.3 ${PLANE_ANGLES})
check(fig3_plane_barrel_paper_ekf spots ${CHECKS}/check_spots.py . --after 8 --before 16 --max-rms 5e-4 ${SCENE_SPOTS})
check(fig3_plane_barrel_paper_ekf summary ${CHECKS}/check_summary.py . status_counts.failed==0 measurements.updates_rejected==0)

# fig3's estimation on the 7-DOF iiwa (the geometry study's second robot): the same expectations.
itasc_example(fig3_plane_barrel_iiwa)
check(fig3_plane_barrel_iiwa estimates ${CHECKS}/check_estimates.py . --from 8 --length-tol 2e-3 --angle-tol-deg 0.3 ${PLANE_ANGLES})
check(fig3_plane_barrel_iiwa spots ${CHECKS}/check_spots.py . --after 8 --before 16 --max-rms 5e-4 ${SCENE_SPOTS})
check(fig3_plane_barrel_iiwa summary ${CHECKS}/check_summary.py . status_counts.failed==0 measurements.updates_rejected==0)

# fig3 with the unscented Kalman filter (estimator.type ukf): the same expectations.
itasc_example(fig3_plane_barrel_ukf)
check(fig3_plane_barrel_ukf estimates ${CHECKS}/check_estimates.py . --from 8 --length-tol 2e-3 --angle-tol-deg 0.3 ${PLANE_ANGLES})
check(fig3_plane_barrel_ukf spots ${CHECKS}/check_spots.py . --after 8 --before 16 --max-rms 5e-4 ${SCENE_SPOTS})
check(fig3_plane_barrel_ukf summary ${CHECKS}/check_summary.py . status_counts.failed==0 measurements.updates_rejected==0)

# `itasc check` prints the effective estimator type (the default ekf, or the file's ukf).
add_test(NAME example.fig3_plane_barrel_ukf.check_type
         COMMAND itasc_cli check ${PROJECT_SOURCE_DIR}/examples/fig3_plane_barrel_ukf.yaml)
set_tests_properties(example.fig3_plane_barrel_ukf.check_type PROPERTIES LABELS example
                     PASS_REGULAR_EXPRESSION "estimator: type ukf \\(unscented Kalman filter")
add_test(NAME example.fig3_plane_barrel_paper_ekf.check_type
         COMMAND itasc_cli check ${PROJECT_SOURCE_DIR}/examples/fig3_plane_barrel_paper_ekf.yaml)
set_tests_properties(example.fig3_plane_barrel_paper_ekf.check_type PROPERTIES LABELS example
                     PASS_REGULAR_EXPRESSION "estimator: type ekf \\(extended Kalman filter\\)")

# fig3 with the sliding-window smoother (estimator.type smoother, issue 12 item 4): the EKF's
# expectations.
itasc_example(fig3_plane_barrel_smoother)
check(fig3_plane_barrel_smoother estimates ${CHECKS}/check_estimates.py . --from 8 --length-tol 2e-3 --angle-tol-deg 0.3 ${PLANE_ANGLES})
check(fig3_plane_barrel_smoother spots ${CHECKS}/check_spots.py . --after 8 --before 16 --max-rms 5e-4 ${SCENE_SPOTS})
check(fig3_plane_barrel_smoother summary ${CHECKS}/check_summary.py . status_counts.failed==0 measurements.updates_rejected==0)
add_test(NAME example.fig3_plane_barrel_smoother.check_type
         COMMAND itasc_cli check ${PROJECT_SOURCE_DIR}/examples/fig3_plane_barrel_smoother.yaml)
set_tests_properties(example.fig3_plane_barrel_smoother.check_type PROPERTIES LABELS example
                     PASS_REGULAR_EXPRESSION "estimator: type smoother \\(sliding-window MAP: window 50 cycles, 2 Gauss-Newton")

# fig3 with the hand-overs of issue 12 (docs/estimation.md): the runs complete without a failed
# cycle, the hand-over happens at 1 s. (No estimate checks yet. fig3_plane_barrel_particle.yaml,
# the particle filter alone for 16 s, is not run here: about 40 s on CI's loaded machine, and
# it does not converge, see docs/estimation.md.)
itasc_example(fig3_plane_barrel_particle_ekf)
check(fig3_plane_barrel_particle_ekf summary ${CHECKS}/check_summary.py . status_counts.failed==0 hand_over_time==1)
itasc_example(fig3_plane_barrel_multi_hypothesis)
check(fig3_plane_barrel_multi_hypothesis summary ${CHECKS}/check_summary.py . status_counts.failed==0 hand_over_time==1)
add_test(NAME example.fig3_plane_barrel_particle.check_type
         COMMAND itasc_cli check ${PROJECT_SOURCE_DIR}/examples/fig3_plane_barrel_particle_ekf.yaml)
set_tests_properties(example.fig3_plane_barrel_particle.check_type PROPERTIES LABELS example
                     PASS_REGULAR_EXPRESSION "estimator: hand-over after 1 s to type ekf")

itasc_example(fig3_plane_barrel_no_fading)
check(fig3_plane_barrel_no_fading estimates ${CHECKS}/check_estimates.py . --from 8 --length-tol 1e-3 --angle-tol-deg 0.1 ${PLANE_ANGLES})
check(fig3_plane_barrel_no_fading spots ${CHECKS}/check_spots.py . --after 8 --before 16 --max-rms 5e-4 ${SCENE_SPOTS})

itasc_example(fig4_barrel_experiment)
check(fig4_barrel_experiment estimates ${CHECKS}/check_estimates.py . --from 5 --length-tol 5e-3 --angle-tol-deg 0.3)
check(fig4_barrel_experiment summary ${CHECKS}/check_summary.py . status_counts.failed==0)

itasc_example(calibration)
check(calibration estimates ${CHECKS}/check_estimates.py . --from 29 --length-tol 1e-3 --angle-tol-deg 0.2
      --angles phil_a,thetal_a,phil_b,thetal_b)
check(calibration summary ${CHECKS}/check_summary.py . status_counts.failed==0)

# --- issue: hardening, fault scenarios -------------------------------------------------------
set(PUMA --urdf ${PROJECT_SOURCE_DIR}/models/puma560.urdf)
itasc_example(faults)
check(faults log ${CHECKS}/check_log.py . --rows 16001 ${PUMA} --require-nees)
check(faults summary ${CHECKS}/check_summary.py . status_counts.watchdog>=1000 measurements.gated>=20
      measurements.skipped>=2000 measurements.updates_rejected==0)
# The barrel's laser occluded for 2 s (4 to 6 s), the plane's stopped from 14 s (watchdog,
# on_timeout: drop_measurement): the task goes on, and the barrel's estimate keeps its value.
check(faults health ${CHECKS}/check_health.py . --never-held --estimate-held 4.01:5.99:xu_b,yu_b --max-qdot-step 0.05
      --qdot-step-after 1.0)
check(faults estimates ${CHECKS}/check_estimates.py . --from 8 --length-tol 2e-3 --angle-tol-deg 0.3 ${PLANE_ANGLES})

itasc_example(fault_unreachable)
check(fault_unreachable log ${CHECKS}/check_log.py . --rows 16001 ${PUMA})
check(fault_unreachable summary ${CHECKS}/check_summary.py . status_counts.damped>=1 status_counts.task_scaled>=1
      status_counts.joint_limited>=1 status_counts.loop_failed>=1 status_counts.active_set>=1)
check(fault_unreachable health ${CHECKS}/check_health.py . --never-held --expect-served b --expect-lost a)

# --- issue: a task that keeps working when a loop breaks -----------------------------------
# The plane's true-spot RMS against the nominal run (the same task with the barrel's path
# inside the silhouette): within 10% (measured: 1.295 and 4.450 um against 1.247 and 4.359 um;
# the iiwa: 1.322 and 4.502 against 1.235 and 4.471; docs/design.md "When a loop breaks").
itasc_example(laser_leaves_barrel)
check(laser_leaves_barrel health ${CHECKS}/check_health.py . --never-held --expect-served a
      --feature b --path-coord alpha --constraint alphab --reacquire-within 0.5
      --nominal ${PROJECT_BINARY_DIR}/examples/laser_tracing_known --plane-constraints xa,ya --rms-within 0.10
      --max-qdot-step 0.02)
set_property(TEST example.laser_leaves_barrel.health APPEND PROPERTY FIXTURES_REQUIRED laser_tracing_known)
check(laser_leaves_barrel log ${CHECKS}/check_log.py . --rows 16001 ${PUMA})
# Tracking over the cycles b is served, against every cycle (b's lost span, where y is the model's).
check(laser_leaves_barrel summary ${CHECKS}/check_summary.py . tracking.alphab.served_rms_after_transient<=0.01
      tracking.xb.served_rms_after_transient<=1e-3 tracking.alphab.rms_after_transient>=0.1
      tracking.xa.served_cycles_after_transient==15001)
# The same on the 7-DOF arm, against laser_tracing_iiwa (its header says what differs).
itasc_example(laser_leaves_barrel_iiwa)
check(laser_leaves_barrel_iiwa health ${CHECKS}/check_health.py . --never-held --expect-served a
      --feature b --path-coord alpha --constraint alphab --reacquire-within 0.5
      --nominal ${PROJECT_BINARY_DIR}/examples/laser_tracing_iiwa --plane-constraints xa,ya --rms-within 0.10
      --max-qdot-step 0.02)
set_property(TEST example.laser_leaves_barrel_iiwa.health APPEND PROPERTY FIXTURES_REQUIRED laser_tracing_iiwa)
check(laser_leaves_barrel_iiwa log ${CHECKS}/check_log.py . --rows 16001 --urdf ${PROJECT_SOURCE_DIR}/models/iiwa7.urdf)
check(laser_leaves_barrel_iiwa summary ${CHECKS}/check_summary.py . tracking.alphab.served_rms_after_transient<=0.01
      tracking.xb.served_rms_after_transient<=1e-3 tracking.alphab.rms_after_transient>=0.1)
itasc_example(fault_wrong_estimate)
check(fault_wrong_estimate health ${CHECKS}/check_health.py . --max-held-s 0.5)
check(fault_wrong_estimate summary ${CHECKS}/check_summary.py . estimate_recoveries.count>=1)
check(fault_wrong_estimate estimates ${CHECKS}/check_estimates.py . --from 14 --length-tol 2e-3 --angle-tol-deg 0.3 ${PLANE_ANGLES})
itasc_example(fault_wrong_estimate_multi_hypothesis)
check(fault_wrong_estimate_multi_hypothesis health ${CHECKS}/check_health.py . --max-held-s 0.5)
check(fault_wrong_estimate_multi_hypothesis summary ${CHECKS}/check_summary.py . estimate_recoveries.count>=1)
check(fault_wrong_estimate_multi_hypothesis estimates ${CHECKS}/check_estimates.py . --from 14 --length-tol 2e-3
      --angle-tol-deg 0.3 ${PLANE_ANGLES})

# --- issue: real robots (joint limits and velocity limits inside the solver) ---------------
itasc_example(joint_limits)
check(joint_limits bounds ${CHECKS}/check_bounds.py . --urdf ${PROJECT_SOURCE_DIR}/models/puma560_narrow_joint4.urdf
      --after 1 --served xa,ya,xb,alphab --max-error 2e-5)
check(joint_limits summary ${CHECKS}/check_summary.py . status_counts.failed==0 status_counts.joint_limited>=1000
      status_counts.task_scaled==0 status_counts.box_path==16001)
itasc_example(joint_limits_iiwa)  # the 7-DOF arm, two joints narrowed
check(joint_limits_iiwa bounds ${CHECKS}/check_bounds.py . --urdf ${PROJECT_SOURCE_DIR}/models/iiwa7_narrow_joints35.urdf
      --after 1 --served xa,ya,xb,alphab --max-error 2e-5)
check(joint_limits_iiwa summary ${CHECKS}/check_summary.py . status_counts.failed==0 status_counts.joint_limited>=1000
      status_counts.task_scaled==0)
# --- issue: real robots (output inequalities: a bounded laser distance) -------------------
itasc_example(laser_distance_bounded)
check(laser_distance_bounded output_bounds ${CHECKS}/check_output_bounds.py . --output za_bounds --lower 0.27 --upper 0.32
      --tol 1e-5 --require-active --after 1 --served xa,ya,xb,alphab --max-error 1.5e-4)
check(laser_distance_bounded summary ${CHECKS}/check_summary.py . status_counts.failed==0 status_counts.inequality_active>=1000
      status_counts.task_scaled>=1000)
# A bounded beam incidence (the derived output b.incidence, at most 20 degrees = 0.349066 rad)
itasc_example(laser_incidence_bounded)
check(laser_incidence_bounded output_bounds ${CHECKS}/check_output_bounds.py . --output inc_b --lower 0 --upper 0.3490658504
      --tol 5e-5 --require-active --after 1 --served xa,ya,xb,alphab --max-error 5e-5)
check(laser_incidence_bounded summary ${CHECKS}/check_summary.py . status_counts.failed==0 "status_counts.inequality_active>=1000"
      status_counts.task_scaled==0)
itasc_example(joint_limits_slow)
check(joint_limits_slow bounds ${CHECKS}/check_bounds.py . --urdf ${PROJECT_SOURCE_DIR}/models/puma560_narrow_joint4.urdf
      --velocity-factor 0.12 --require-scaled)
check(joint_limits_slow summary ${CHECKS}/check_summary.py . status_counts.failed==0 status_counts.task_scaled>=100)
