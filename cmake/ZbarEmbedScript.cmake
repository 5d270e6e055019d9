# Writes the bytes of INPUT as a hex array so that no delimiter in the text can break the C++.
file(READ ${INPUT} content HEX)
string(LENGTH "${content}" hexlen)
math(EXPR size "${hexlen} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${content}")
file(WRITE ${OUTPUT}.tmp
  "#include <string_view>\nnamespace zbar::embedded {\nstatic const char ${SYMBOL}_bytes[] = {${bytes}0};\n"
  "extern const std::string_view ${SYMBOL};\nconst std::string_view ${SYMBOL}(${SYMBOL}_bytes, ${size});\n}\n")
file(RENAME ${OUTPUT}.tmp ${OUTPUT})
