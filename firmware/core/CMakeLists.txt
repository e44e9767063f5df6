# The portable firmware core as a static library for the host. Sources are
# globbed so that the generated codec and each concept's file join without
# editing this list; the cross-compile check (tools/cross_check.sh) builds the
# same files for a 32-bit RISC-V target.
file(GLOB SG_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/proto/*.cpp)
add_library(sg_core STATIC ${SG_CORE_SOURCES})
target_include_directories(sg_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(sg_core PRIVATE ${SG_WARNINGS} -fno-exceptions -fno-rtti)
