# zbar_embed_text(<target> <file> <symbol>): compiles <file> into <target> as
#   extern const std::string_view <symbol>;  (in namespace zbar::embedded)
# so the binary carries the default machine and needs no data directory at run time.
function(zbar_embed_text target file symbol)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${symbol}.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${file} -DOUTPUT=${out} -DSYMBOL=${symbol}
            -P ${PROJECT_SOURCE_DIR}/cmake/ZbarEmbedScript.cmake
    DEPENDS ${file} ${PROJECT_SOURCE_DIR}/cmake/ZbarEmbedScript.cmake
    COMMENT "Embedding ${file}")
  target_sources(${target} PRIVATE ${out})
endfunction()
