clutchctl_cpp_tests(. clutchctl_core test_laws test_plant test_controller test_closed_loop test_no_alloc
                    test_truck_plant test_robust test_baselines test_fields test_table_metrics)
