# The emulator: plant/encoder/radio/device models (sg_sim_models), the world
# that runs the unchanged firmware core on them (sg_sim_world), the
# syncgraph-emu executable and two calibration tools.
add_library(sg_sim_models STATIC
  src/leg_plant.cpp
  src/encoder.cpp
  src/sim_devices.cpp
  src/radio_channel.cpp)
target_include_directories(sg_sim_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sg_sim_models PUBLIC sg_core)
target_compile_options(sg_sim_models PRIVATE ${SG_WARNINGS})

add_library(sg_sim_world STATIC
  src/world.cpp
  src/fd_serial.cpp
  src/endpoint.cpp
  src/scheduler.cpp
  src/cli_options.cpp)
target_link_libraries(sg_sim_world PUBLIC sg_sim_models sg_core)
target_compile_options(sg_sim_world PRIVATE ${SG_WARNINGS})

add_executable(syncgraph-emu src/emu_main.cpp)
target_link_libraries(syncgraph-emu PRIVATE sg_sim_world)
target_compile_options(syncgraph-emu PRIVATE ${SG_WARNINGS})

# Calibration tools: the free-running frequency curve and the Fig. 2A sweep on the plant alone.
add_executable(sg-plant-curve tools/plant_curve.cpp)
target_link_libraries(sg-plant-curve PRIVATE sg_sim_models)
target_compile_options(sg-plant-curve PRIVATE ${SG_WARNINGS})
add_executable(sg-plant-sweep tools/plant_sweep.cpp)
target_link_libraries(sg-plant-sweep PRIVATE sg_sim_models)
target_compile_options(sg-plant-sweep PRIVATE ${SG_WARNINGS})
