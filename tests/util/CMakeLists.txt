# One test binary per unit of d2delta::util.
foreach(unit json_text csv_table file_text sha256)
  d2delta_add_test(util_${unit}_test ${unit}_test.cc d2delta::util)
endforeach()
