file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp")
if(bench_sources)
  add_executable(tagnav_bench ${bench_sources})
  target_link_libraries(tagnav_bench PRIVATE tagnav::tagnav benchmark::benchmark benchmark::benchmark_main
                                             tagnav::warnings)
endif()
