# The dashboard in a real browser: headless Chromium driven by Selenium (Debian's chromium,
# chromium-driver, python3-selenium). Skipped (77) where Chromium is not installed.
add_test(NAME browser.dashboard
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_browser_test.sh 216 ${PROJECT_BINARY_DIR})
set_tests_properties(browser.dashboard PROPERTIES
  LABELS "browser;system" TIMEOUT 420 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
  ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
