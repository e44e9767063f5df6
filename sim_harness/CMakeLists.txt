# The emulator: plant/encoder/radio/device models (sg_sim_models), the world
# that runs the unchanged firmware core on them (sg_sim_world), the
# syncgraph-emu executable and two calibration tools.
set(SG_SIM_MODEL_SOURCES
  src/leg_plant.cpp
  src/encoder.cpp
  src/sim_devices.cpp
  src/radio_channel.cpp
  src/airtime.cpp
  src/air_medium.cpp)
set(SG_SIM_WORLD_SOURCES
  src/world.cpp
  src/fd_serial.cpp
  src/endpoint.cpp
  src/scheduler.cpp
  src/cli_options.cpp)

add_library(sg_sim_models STATIC ${SG_SIM_MODEL_SOURCES})
target_include_directories(sg_sim_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sg_sim_models PUBLIC sg_core)
target_compile_options(sg_sim_models PRIVATE ${SG_WARNINGS})

add_library(sg_sim_world STATIC ${SG_SIM_WORLD_SOURCES})
target_link_libraries(sg_sim_world PUBLIC sg_sim_models sg_core)
target_compile_options(sg_sim_world PRIVATE ${SG_WARNINGS})

# The emulator spends most of its time in small calls between the models and
# the core (the module's state outputs, clock reads, PWM and radio calls),
# which only the linker sees from both sides: the executable is built as one
# program with link-time optimisation, from the three libraries' sources, so
# that the core library the tests and benchmarks link stays as it is. The
# arithmetic stays IEEE (no fast-math; the core's files keep their own
# options, -ffp-contract=off among them), so the telemetry is the same to the
# bit. Sanitizer builds and compilers without it link the libraries instead.
include(CheckIPOSupported)
check_ipo_supported(RESULT SG_EMU_LTO OUTPUT SG_EMU_LTO_WHY LANGUAGES CXX)
if(SG_EMU_LTO AND NOT SG_SANITIZE)
  get_target_property(SG_CORE_EMU_SOURCES sg_core SOURCES)
  get_target_property(SG_CORE_EMU_OPTIONS sg_core COMPILE_OPTIONS)
  get_target_property(SG_CORE_EMU_INCLUDES sg_core INTERFACE_INCLUDE_DIRECTORIES)
  set_source_files_properties(${SG_CORE_EMU_SOURCES} PROPERTIES COMPILE_OPTIONS "${SG_CORE_EMU_OPTIONS}")
  add_executable(syncgraph-emu src/emu_main.cpp ${SG_SIM_WORLD_SOURCES} ${SG_SIM_MODEL_SOURCES} ${SG_CORE_EMU_SOURCES})
  target_include_directories(syncgraph-emu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${SG_CORE_EMU_INCLUDES})
  set_property(TARGET syncgraph-emu PROPERTY INTERPROCEDURAL_OPTIMIZATION ON)
  target_compile_options(syncgraph-emu PRIVATE ${SG_WARNINGS})
else()
  add_executable(syncgraph-emu src/emu_main.cpp)
  target_link_libraries(syncgraph-emu PRIVATE sg_sim_world)
  target_compile_options(syncgraph-emu PRIVATE ${SG_WARNINGS})
endif()

# Calibration tools: the free-running frequency curve and the Fig. 2A sweep on the plant alone.
add_executable(sg-plant-curve tools/plant_curve.cpp)
target_link_libraries(sg-plant-curve PRIVATE sg_sim_models)
target_compile_options(sg-plant-curve PRIVATE ${SG_WARNINGS})
add_executable(sg-plant-sweep tools/plant_sweep.cpp)
target_link_libraries(sg-plant-sweep PRIVATE sg_sim_models)
target_compile_options(sg-plant-sweep PRIVATE ${SG_WARNINGS})

# `cmake --install` (and the Python package's build, which puts it beside the
# `syncgraph` script) installs the emulator only; the calibration tools stay in the build tree.
if(DEFINED SKBUILD_SCRIPTS_DIR)
  set(SG_EMU_BIN_DIR ${SKBUILD_SCRIPTS_DIR})
else()
  set(SG_EMU_BIN_DIR bin)
endif()
install(TARGETS syncgraph-emu RUNTIME DESTINATION ${SG_EMU_BIN_DIR} COMPONENT emulator)
