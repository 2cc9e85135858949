# One GoogleTest executable per test/test_*.cu file, each test registered with CTest.
find_package(GTest REQUIRED)
# Eigen: dense direct solves in double as references (e.g. test_stokesian_dynamics_solver).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(GoogleTest)
include(StokesianSources)
file(GLOB STOKESIAN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cu)
foreach(source IN LISTS STOKESIAN_TEST_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  stokesian_add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main Eigen3::Eigen)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # ctest --parallel runs several OpenMP programs at once: passive waiting keeps the idle threads
  # of one test from spinning on the cores another test needs (oversubscription otherwise costs
  # 10-100x on a 2-core CI machine).
  # test_backend alone: Memory.BytesInUseFollowsAllocations reads the whole GPU's memory use, which
  # tests running beside it would change.
  set(serial "")
  if(name STREQUAL "test_backend")
    set(serial RUN_SERIAL TRUE)
  endif()
  # The statistical tests of these files take 1-6 minutes each on a GPU (thousands of small,
  # latency-bound solves; H100: StokesianDynamics.EquilibriumIsStationary… 334 s): a high COST makes
  # ctest --parallel start them first, so they no longer extend the run after the rest is done
  # (the first H100 run started them at 90% of the list: 404 s wall for 2196 s of tests on 12).
  set(cost 1)
  if(name MATCHES "^test_(stokesian_dynamics|lanczos|open_rpy_mobility|pse|pse_brownian_dynamics|stochastic_trapezoidal|far_field_brownian_force)$")
    set(cost 1000)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 COST ${cost} ENVIRONMENT OMP_WAIT_POLICY=PASSIVE ${serial})
endforeach()

# The seasd_shear example resumed from its checkpoint reproduces the uninterrupted run byte for
# byte: on the CPU backend with one thread only, where every sum has a fixed order (atomic
# accumulation on the GPU or over several threads changes the last digits).
if(STOKESIAN_BUILD_EXAMPLES AND STOKESIAN_BACKEND_RESOLVED STREQUAL "cpu")
  add_test(NAME Examples.SeasdShearResumeReproducesTheUninterruptedRun
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:seasd_shear> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/seasd_shear_resume
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/example_seasd_shear_resume.cmake)
  set_tests_properties(Examples.SeasdShearResumeReproducesTheUninterruptedRun PROPERTIES
                       ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=PASSIVE" TIMEOUT 300)
endif()
