add_library(zbar_reports
  src/io.cpp)
add_library(zbar::reports ALIAS zbar_reports)
target_include_directories(zbar_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(zbar_reports
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE zbar::warnings)
