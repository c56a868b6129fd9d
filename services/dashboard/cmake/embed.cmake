# Writes web_assets.hpp: each file of the web UI as a raw string literal (the dashboard is one
# executable; a greenhouse PC has no web server or CDN to fetch the pages from).
# -DOUT=<header> -DSRC=<web dir>
set(content "#pragma once\n// Generated from services/dashboard/web by embed.cmake: do not edit.\nnamespace iwm::dashboard::web {\n")
foreach(pair "kIndexHtml;index.html" "kAppJs;app.js" "kStyleCss;style.css")
  list(GET pair 0 name)
  list(GET pair 1 file)
  file(READ "${SRC}/${file}" body)
  string(FIND "${body}" ")IWMWEB\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${file} contains the raw string delimiter )IWMWEB\"")
  endif()
  string(APPEND content "inline constexpr const char* ${name} = R\"IWMWEB(${body})IWMWEB\";\n")
endforeach()
string(APPEND content "}  // namespace iwm::dashboard::web\n")
file(WRITE "${OUT}.tmp" "${content}")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
