find_package(doctest REQUIRED)
add_executable(foamjam_tests
  test_main.cpp
)
target_link_libraries(foamjam_tests PRIVATE foamjam_core doctest::doctest)
