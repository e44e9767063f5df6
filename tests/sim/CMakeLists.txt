# Unit tests of the emulator: models (plant, encoder, radio, devices), CLI, scheduler, fd serial link.
add_executable(sg_sim_tests
  test_main.cpp
  test_leg_plant.cpp
  test_encoder.cpp
  test_radio_channel.cpp
  test_air_medium.cpp
  test_devices.cpp
  test_cli_options.cpp
  test_scheduler.cpp
  test_fd_serial.cpp
  test_endpoint.cpp
  test_scheduler_world.cpp
  test_radio_broadcast.cpp)
target_link_libraries(sg_sim_tests PRIVATE sg_sim_world sg_doctest)
target_compile_options(sg_sim_tests PRIVATE ${SG_WARNINGS})
add_test(NAME sim_models COMMAND sg_sim_tests)
