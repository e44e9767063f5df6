# The portable firmware core (firmware/core) as an ESP-IDF component. Its
# sources are globbed. No CONFIGURE_DEPENDS: ESP-IDF reads every component
# CMakeLists in script mode first, which rejects it (re-run configure after
# adding a core file).
set(SG_CORE_DIR ${CMAKE_CURRENT_LIST_DIR}/../../../core)
file(GLOB SG_CORE_SRCS ${SG_CORE_DIR}/src/*.cpp ${SG_CORE_DIR}/src/proto/*.cpp)
idf_component_register(SRCS ${SG_CORE_SRCS} INCLUDE_DIRS ${SG_CORE_DIR}/include)
# The tick's float path; -O2 regardless of the project's size optimisation.
target_compile_options(${COMPONENT_LIB} PRIVATE -O2)
