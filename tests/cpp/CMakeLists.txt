clutchctl_cpp_tests(. clutchctl_core test_laws test_plant test_controller test_closed_loop test_no_alloc
                    test_truck_plant test_change_schedule test_robust test_baselines test_fields test_table_metrics)
# Controller IV's parts (cpp/controller/robust/), one program each.
clutchctl_cpp_tests(robust clutchctl_core test_pulse_planner test_rest_detector test_savitzky_golay
                    test_valve_air test_load_estimator test_pulse_lessons test_landing_aim)
