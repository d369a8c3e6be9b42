# libFuzzer targets for the parsers (issue 15, docs/reliability.md "Fuzzing"). Built only with
# -DTAGNAV_BUILD_FUZZ=ON and clang, in a build directory of their own:
#   cmake -S . -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DTAGNAV_BUILD_FUZZ=ON \
#         -DTAGNAV_SANITIZE=ON -DTAGNAV_BUILD_TESTS=OFF -DTAGNAV_BUILD_BENCH=OFF \
#         -DTAGNAV_BUILD_PYTHON=OFF -DTAGNAV_CCACHE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
#         "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1"
#   cmake --build build/fuzz --target tagnav_fuzz -j2
#   fuzz/run.sh build/fuzz 5        # every target for 5 s (CI); longer by hand
# Each target gets a seed corpus built from tests/data (and scenarios/) at configure time in
# <build>/fuzz/corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TAGNAV_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()

# Coverage instrumentation for the libraries the targets reach (the sanitizers come from
# TAGNAV_SANITIZE through tagnav::sanitize).
set(fuzz_modules core math geo site io ranging sim filter estimators)
foreach(module IN LISTS fuzz_modules)
  target_compile_options(tagnav_${module} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
# Without comparison tracing in the numerical modules: it guides the mutator towards the
# constants a parser compares against, while in a filter's loops (Eigen's fixed-size loops, a
# search over thousands of hypotheses) it only traces loop counters — 54 % of the follow
# target's time (session 18, perf). Edge coverage stays.
foreach(module IN ITEMS math filter estimators)
  target_compile_options(tagnav_${module} PRIVATE -fno-sanitize-coverage=trace-cmp)
endforeach()

add_custom_target(tagnav_fuzz)
set(corpus_root "${CMAKE_CURRENT_BINARY_DIR}/corpus")
# tagnav_fuzz_target(NAME MODULE)
function(tagnav_fuzz_target name module)
  add_executable(tagnav_fuzz_${name} ${name}_fuzz.cpp)
  target_link_libraries(tagnav_fuzz_${name} PRIVATE tagnav::${module} tagnav::warnings
                                                    tagnav::sanitize)
  target_compile_options(tagnav_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(tagnav_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(tagnav_fuzz_${name} PRIVATE TAGNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(tagnav_fuzz tagnav_fuzz_${name})
  file(MAKE_DIRECTORY "${corpus_root}/${name}")
endfunction()

tagnav_fuzz_target(event_line io)
tagnav_fuzz_target(dataset io)
tagnav_fuzz_target(samples_csv ranging)
tagnav_fuzz_target(ranging_model ranging)
tagnav_fuzz_target(scenario_yaml sim)
tagnav_fuzz_target(method_config estimators)
tagnav_fuzz_target(locate estimators)
tagnav_fuzz_target(follow estimators)

# Seed corpora from the test data.
set(data "${PROJECT_SOURCE_DIR}/tests/data")
file(GLOB event_seeds "${CMAKE_CURRENT_SOURCE_DIR}/corpus/event_line/*")
file(COPY ${event_seeds} DESTINATION "${corpus_root}/event_line")
foreach(dataset_dir valid_small faulty_small)
  file(GLOB dataset_files "${data}/${dataset_dir}/*.csv" "${data}/${dataset_dir}/*.yaml")
  foreach(dataset_file IN LISTS dataset_files)
    get_filename_component(file_name "${dataset_file}" NAME)
    file(READ "${dataset_file}" content)
    file(WRITE "${corpus_root}/dataset/${dataset_dir}_${file_name}" "${file_name}\n${content}")
  endforeach()
endforeach()
# locate: byte 0 picks the method (mod the number of methods: characters 64..71 cover eight),
# then one file of valid_small as the dataset target takes it.
file(GLOB locate_files "${data}/valid_small/*.csv" "${data}/valid_small/dataset.yaml")
list(FILTER locate_files EXCLUDE REGEX "groundtruth")
foreach(code RANGE 64 71)
  string(ASCII ${code} method_byte)
  foreach(locate_file IN LISTS locate_files)
    get_filename_component(file_name "${locate_file}" NAME)
    file(READ "${locate_file}" content)
    file(WRITE "${corpus_root}/locate/${code}_${file_name}" "${method_byte}${file_name}\n${content}")
  endforeach()
endforeach()
# follow: byte 0 picks the method, then the event_line seeds (valid_small's events as lines,
# junk) as the stream.
foreach(code RANGE 64 71)
  string(ASCII ${code} method_byte)
  foreach(event_seed IN LISTS event_seeds)
    get_filename_component(seed_name "${event_seed}" NAME)
    file(READ "${event_seed}" content)
    file(WRITE "${corpus_root}/follow/${code}_${seed_name}" "${method_byte}${content}")
  endforeach()
endforeach()
file(GLOB sample_seeds "${data}/ranging/*.csv")
file(COPY ${sample_seeds} DESTINATION "${corpus_root}/samples_csv")
file(GLOB model_seeds "${CMAKE_CURRENT_SOURCE_DIR}/corpus/ranging_model/*")
file(COPY ${model_seeds} DESTINATION "${corpus_root}/ranging_model")
file(GLOB scenario_seeds "${PROJECT_SOURCE_DIR}/scenarios/*.yaml")
file(COPY ${scenario_seeds} DESTINATION "${corpus_root}/scenario_yaml")
file(GLOB config_seeds "${CMAKE_CURRENT_SOURCE_DIR}/corpus/method_config/*")
file(COPY ${config_seeds} DESTINATION "${corpus_root}/method_config")
