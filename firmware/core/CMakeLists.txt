# The portable firmware core as a static library for the host. Sources are
# globbed so that the generated codec and each concept's file join without
# editing this list; the cross-compile check (tools/cross_check.sh) builds the
# same files for a 32-bit RISC-V target.
file(GLOB SG_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/proto/*.cpp)
add_library(sg_core STATIC ${SG_CORE_SOURCES})
target_include_directories(sg_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# -ffp-contract=off: the law's float path gives the same bits here as on the
# chip only if no compiler fuses a*b+c (GCC's ISO mode already does not, clang
# and GNU mode may).
target_compile_options(sg_core PRIVATE ${SG_WARNINGS} -fno-exceptions -fno-rtti -ffp-contract=off)
