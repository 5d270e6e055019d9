# The report pages in a real browser: headless Chromium (Debian package chromium) renders
# index.html of a study report, a calibration report and an estimate report; every image must load, the
# console must stay free of errors and the screenshot must not be blank. Skipped (exit 77,
# with the reason) only where Chromium is not installed.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(ZBAR_CHROMIUM NAMES chromium chromium-browser)
if(NOT ZBAR_CHROMIUM)
  set(ZBAR_CHROMIUM "")
endif()
foreach(kind study calibration estimate)
  add_test(NAME Browser.${kind}_report_renders
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_page.py
      --chromium "${ZBAR_CHROMIUM}" --zbar $<TARGET_FILE:zbar> --kind ${kind}
      --work ${CMAKE_CURRENT_BINARY_DIR}/${kind})
  set_tests_properties(Browser.${kind}_report_renders PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()
