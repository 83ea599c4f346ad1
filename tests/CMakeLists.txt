find_package(GTest REQUIRED)
include(GoogleTest)

# Tests are labelled by tier: "quick" runs in seconds and first; "slow" runs the real CT and
# long simulations. ctest -L quick runs the first tier alone.
function(medspring_test name)
  cmake_parse_arguments(T "GL" "LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main medspring_options)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    MEDSPRING_SHARED_DATA="${MEDSPRING_SHARED_DATA}"
    MEDSPRING_CLI="$<TARGET_FILE:medspring_cli>")
  if(NOT T_LABEL)
    set(T_LABEL quick)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(MEDSPRING_SANITIZE)
    # ASan+UBSan at -O1 runs the solvers 3-4x slower than the release build.
    math(EXPR T_TIMEOUT "${T_TIMEOUT} * 4")
  endif()
  set(env "")
  if(T_GL AND MEDSPRING_SANITIZE)
    # Mesa's driver leaves ~100 bytes behind when it unloads (frames in no module LSan can
    # name); the leak check stays on everywhere else.
    set(env ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT} ${env} DISCOVERY_TIMEOUT 60)
endfunction()

# The shared real data (CT and reference masks) lives beside the project, never inside it.
set(MEDSPRING_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder holding abdomen_ct_3mm/")

medspring_test(test_core SOURCES core/test_staged_output.cpp core/test_png.cpp core/test_plot.cpp LIBS medspring_core)
medspring_test(test_mesh SOURCES mesh/test_icosphere.cpp mesh/test_topology.cpp mesh/test_self_intersection.cpp
  mesh/test_remesh.cpp mesh/test_mesh_io.cpp mesh/test_repair.cpp LIBS medspring_mesh)
medspring_test(test_image SOURCES image/test_volume.cpp image/test_distance_transform.cpp image/test_filters.cpp
  image/test_volume_io.cpp image/test_phantom.cpp image/test_mask_metrics.cpp LIBS medspring_image)
medspring_test(test_segment SOURCES segment/test_mesh_to_mask.cpp segment/test_intensity_model.cpp
  segment/test_balloon_phantom.cpp segment/test_surface_ready.cpp segment/test_balloon_stop.cpp
  LIBS medspring_segment)
medspring_test(test_model SOURCES model/test_spring_forces.cpp model/test_surface_model.cpp model/test_model_io.cpp
  model/test_clusters.cpp model/test_volume_term.cpp
  LIBS medspring_model)
medspring_test(test_solve SOURCES solve/test_known_answers.cpp solve/test_spring_kernels.cpp solve/test_low_rank_correction.cpp
  solve/test_dampers.cpp solve/test_thread_trial.cpp LIBS medspring_solve)
medspring_test(test_interact SOURCES interact/test_interactions.cpp interact/test_simulation_state.cpp LIBS medspring_interact)
medspring_test(test_global_step SOURCES interact/test_global_step.cpp LIBS medspring_interact)
medspring_test(test_stress SOURCES interact/test_stress.cpp LIBS medspring_interact LABEL slow TIMEOUT 900)
medspring_test(test_soak SOURCES scenario/test_soak.cpp LIBS medspring_scenario)
medspring_test(test_medial SOURCES medial/test_skeleton.cpp medial/test_medial_rep.cpp LIBS medspring_medial)
medspring_test(test_scenario SOURCES scenario/test_scenario.cpp scenario/test_checkpoint.cpp LIBS medspring_scenario)
medspring_test(test_fem SOURCES fem/test_tet_mesh.cpp fem/test_elasticity.cpp fem/test_statics.cpp fem/test_statics_volume.cpp
  fem/test_quadratic.cpp fem/test_self_contact.cpp LIBS medspring_fem)
# CalculiX (ccx) as an independent solver of the global-force problem; fails without ccx.
medspring_test(test_calculix SOURCES fem/test_calculix.cpp LIBS medspring_fem medspring_mesh LABEL slow TIMEOUT 300)
medspring_test(test_validate SOURCES validate/test_validate.cpp LIBS medspring_validate medspring_hybrid)
medspring_test(test_tune SOURCES tune/test_tune.cpp LIBS medspring_tune)
medspring_test(test_hybrid SOURCES hybrid/test_hybrid_model.cpp LIBS medspring_hybrid medspring_scenario)
if(MEDSPRING_BUILD_RENDER)
  medspring_test(test_render SOURCES render/test_render.cpp LIBS medspring_render GL)
endif()
medspring_test(test_realtime SOURCES realtime/test_realtime_loop.cpp LIBS medspring_realtime)
medspring_test(test_api SOURCES api/test_tissue.cpp LIBS medspring_api)

# The C API from a program written in C, against the C library alone.
add_executable(test_c_api api/test_c_api.c)
# Compiled as C99; linked by the C++ driver, as a C program on a C++ library is, so a sanitizer
# tree's runtimes include their C++ parts.
set_target_properties(test_c_api PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON LINKER_LANGUAGE CXX)
# medspring_options: the warnings, and in a sanitizer tree the runtimes the libraries need.
target_link_libraries(test_c_api PRIVATE medspring_c medspring_options m)
add_test(NAME CApi.FromC COMMAND test_c_api ${CMAKE_CURRENT_BINARY_DIR}/c_api_phantom)
set_tests_properties(CApi.FromC PROPERTIES LABELS quick TIMEOUT 300)
# The shared libraries export medspring's symbols alone.
add_test(NAME SharedLibraries.ExportOnlyMedspringsSymbols
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/api/check_exports.sh $<TARGET_FILE:medspring> $<TARGET_FILE:medspring_c>)
set_tests_properties(SharedLibraries.ExportOnlyMedspringsSymbols PROPERTIES LABELS quick)
medspring_test(test_cli SOURCES e2e/test_cli_errors.cpp e2e/test_cli_limits.cpp e2e/test_cli_surfaces.cpp
  e2e/test_cli_bench.cpp
  LIBS medspring_mesh)
medspring_test(test_cli_inputs SOURCES e2e/test_cli_inputs.cpp LIBS medspring_mesh)
medspring_test(test_cli_medial SOURCES e2e/test_cli_medial.cpp LIBS medspring_image)
medspring_test(test_cli_simulate SOURCES e2e/test_cli_simulate.cpp LIBS medspring_image)
medspring_test(test_cli_validate SOURCES e2e/test_cli_validate.cpp LIBS medspring_image medspring_mesh LABEL slow TIMEOUT 900)
if(MEDSPRING_BUILD_VIEWER)
  medspring_test(test_cli_view SOURCES e2e/test_cli_view.cpp LIBS medspring_image GL)
endif()
medspring_test(test_real_ct SOURCES e2e/test_real_ct.cpp LIBS medspring_core LABEL slow TIMEOUT 900)
medspring_test(test_real_organs SOURCES e2e/test_real_organs.cpp LIBS medspring_core LABEL slow TIMEOUT 900)

# Every code block of docs/embedding.md is quoted from a file CI runs.
add_test(NAME Docs.EmbeddingCodeBlocksComeFromFilesCiRuns
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_doc_examples.py ${PROJECT_SOURCE_DIR}/docs/embedding.md)
set_tests_properties(Docs.EmbeddingCodeBlocksComeFromFilesCiRuns PROPERTIES LABELS quick)

# The ablation (scripts/ablation.py, Debian's python3): one small variant end to end, and the
# docs' table against the committed CSV.
add_test(NAME ablation.smoke
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/ablation.py smoke
    --medspring $<TARGET_FILE:medspring_cli> --out ${CMAKE_CURRENT_BINARY_DIR}/ablation_smoke)
add_test(NAME ablation.docs_table
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/ablation.py check
    ${PROJECT_SOURCE_DIR}/docs/ablation.csv ${PROJECT_SOURCE_DIR}/docs/hybrid.md)
set_tests_properties(ablation.smoke ablation.docs_table PROPERTIES LABELS quick TIMEOUT 120)

# The README's headline figures are on docs/results.md with the same values, each under its
# command, machine and date; and the check catches a value that is not.
add_test(NAME Docs.ReadmeHeadlineFiguresAreOnTheResultsPage
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/results.py check
                 ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/results.md)
add_test(NAME Docs.TheResultsCheckCatchesAChangedFigure
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/results.py selftest
                 ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/results.md)
set_tests_properties(Docs.ReadmeHeadlineFiguresAreOnTheResultsPage
                     Docs.TheResultsCheckCatchesAChangedFigure PROPERTIES LABELS quick)
