# System tests: the graph split over two network namespaces joined by a veth pair (label
# `system`), and faults: services killed with SIGKILL mid-visit and restarted (label `fault`).
# They need root (namespaces, nftables) and skip with 77 without it, unless CI=true.
# Domains 200-214 (docs/testing.md).
add_executable(iwm_system_observer observer.cpp)
target_link_libraries(iwm_system_observer PRIVATE iwm_dds nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_system_observer)

set(iwm_system_env "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}" "IWM_BUILD_DIR=${PROJECT_BINARY_DIR}")

add_test(NAME system.installer
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/installer_test.sh" "${PROJECT_BINARY_DIR}")
set_tests_properties(system.installer PROPERTIES LABELS "unit;system" TIMEOUT 60)

add_test(NAME system.shm_clean COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/shm_clean_test.sh")
set_tests_properties(system.shm_clean PROPERTIES LABELS "unit;system" TIMEOUT 60)

add_test(NAME system.two_host.loss10
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/two_host.sh" --case loss --domain 200 --visits 3
                 --build-dir "${PROJECT_BINARY_DIR}")
add_test(NAME system.two_host.cut10s
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/two_host.sh" --case cut --domain 201 --visits 2
                 --build-dir "${PROJECT_BINARY_DIR}")
set_tests_properties(system.two_host.loss10 system.two_host.cut10s PROPERTIES
  LABELS system TIMEOUT 420 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
  ENVIRONMENT "${iwm_system_env}")

# Fleet (issue 16): two UGVs, each on a namespace host of its own, ugv1 killed in
# the middle of a return with the container on board and started again; domain 206.
add_test(NAME system.fleet.ugv_killed
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/fleet.sh" --domain 206 --visits 3
                 --build-dir "${PROJECT_BINARY_DIR}")
set_tests_properties(system.fleet.ugv_killed PROPERTIES
  LABELS system TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
  ENVIRONMENT "${iwm_system_env}")

add_test(NAME fault.kill_restart
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/faults.sh" --domain 203
                 --build-dir "${PROJECT_BINARY_DIR}")
set_tests_properties(fault.kill_restart PROPERTIES
  LABELS fault TIMEOUT 420 RUN_SERIAL TRUE ENVIRONMENT "${iwm_system_env}")

# Soak (label soak, domain 205): 14 simulated days at 4,000x on two namespace hosts with 10 %
# loss, a random service SIGKILLed every 40 s, old commands, events and forged clocks replayed
# by an outside participant (iwm_system_replayer). The long form: docs/testing.md.
add_executable(iwm_system_replayer replayer.cpp)
target_link_libraries(iwm_system_replayer PRIVATE iwm_dds nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_system_replayer)
add_test(NAME soak.short
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/soak.sh" --domain 205 --days 14 --speedup 4000
                 --kill-every 40 --seed 17 --build-dir "${PROJECT_BINARY_DIR}")
set_tests_properties(soak.short PROPERTIES
  LABELS soak TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77 ENVIRONMENT "${iwm_system_env}")
