# Script mode (cmake -P): the man pages of nfbench, each of its subcommands (the nested ones too,
# nfbench-db-backup) and nfbench-gui, written by help2man from the programs' own --help, so they
# cannot drift from the options (docs/install.md "Man pages"). The subcommands are read from the
# "Subcommands:" section of each --help, so a new command gets its page without an edit here.
# In: NFBENCH, NFBENCH_GUI (may be empty), HELP2MAN, OUT_DIR, VERSION, DOC_ROOT, EXAMPLES_DIR.
cmake_minimum_required(VERSION 3.20)
file(REMOVE_RECURSE "${OUT_DIR}")
file(MAKE_DIRECTORY "${OUT_DIR}")
# nfbench-gui builds a QApplication before it parses its options.
set(ENV{QT_QPA_PLATFORM} offscreen)
set(pages "")

# The "Subcommands:" section of `prog words --help`: sets <out_names> and <out_texts> (lists).
function(nf_subcommands prog words out_names out_texts)
  execute_process(COMMAND ${prog} ${words} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${prog} ${words} --help exited ${rc}")
  endif()
  string(REPLACE ";" "," help "${help}")
  string(REPLACE "\n" ";" lines "${help}")
  set(names "")
  set(texts "")
  set(in_section FALSE)
  foreach(line IN LISTS lines)
    if(line STREQUAL "Subcommands:")
      set(in_section TRUE)
    elseif(in_section AND line MATCHES "^  ([a-z][a-z0-9-]*)  +(.*)$")
      list(APPEND names "${CMAKE_MATCH_1}")
      list(APPEND texts "${CMAKE_MATCH_2}")
    elseif(in_section)
      set(in_section FALSE)
    endif()
  endforeach()
  set(${out_names} "${names}" PARENT_SCOPE)
  set(${out_texts} "${texts}" PARENT_SCOPE)
endfunction()

# One page: <page>.1.gz from `prog words --help`, its title and NAME line its own (help2man
# names every page after the program file otherwise).
function(nf_page prog words page summary see_also)
  string(REPLACE ";" " " word_text "${words}")
  set(include_file "${OUT_DIR}/${page}.h2m")
  file(WRITE "${include_file}"
       "[FILES]\n${DOC_ROOT}/README.md and ${DOC_ROOT}/docs/: the manual.\n.br\n"
       "${EXAMPLES_DIR}/: example campaign plans (run one by name: nfbench run --campaign demo),"
       " parameter files and IMU profiles.\n\n[SEE ALSO]\n${see_also}\n")
  execute_process(COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section=1 "--version-string=${VERSION}"
                          "--name=${summary}" "--help-option=${word_text} --help" "--include=${include_file}"
                          "--output=${OUT_DIR}/${page}.1" ${prog}
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "help2man for ${page} exited ${rc}")
  endif()
  file(REMOVE "${include_file}")
  file(READ "${OUT_DIR}/${page}.1" text)
  get_filename_component(prog_name "${prog}" NAME)
  string(TOUPPER "${prog_name}" prog_upper)
  string(TOUPPER "${page}" page_upper)
  string(REPLACE ".TH ${prog_upper} " ".TH ${page_upper} " text "${text}")
  string(REGEX REPLACE "\n${prog_name} \\\\- " "\n${page} \\\\- " text "${text}")
  file(WRITE "${OUT_DIR}/${page}.1" "${text}")
  # gzip -n: no name or time stamp in the archive, so the package is reproducible.
  execute_process(COMMAND gzip -9nf "${OUT_DIR}/${page}.1" RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "gzip ${page}.1 failed")
  endif()
endfunction()

# The subcommands of `words`, recursively, each with its own page.
function(nf_pages_below prog words page_prefix)
  nf_subcommands(${prog} "${words}" names texts)
  list(LENGTH names n)
  if(n EQUAL 0)
    return()
  endif()
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    list(GET names ${i} name)
    list(GET texts ${i} text)
    set(sub_words ${words} ${name})
    nf_page(${prog} "${sub_words}" "${page_prefix}-${name}" "${text}" "${page_prefix}(1)")
    nf_pages_below(${prog} "${sub_words}" "${page_prefix}-${name}")
  endforeach()
endfunction()

nf_subcommands(${NFBENCH} "" top_names top_texts)
set(see_also "")
foreach(name IN LISTS top_names)
  string(APPEND see_also "nfbench-${name}(1), ")
endforeach()
nf_page(${NFBENCH} "" nfbench "hardware-in-the-loop test bench for IMU north-finding" "${see_also}nfbench-gui(1)")
nf_pages_below(${NFBENCH} "" nfbench)
if(NFBENCH_GUI)
  nf_page(${NFBENCH_GUI} "" nfbench-gui "the north-finding test bench's desktop app" "nfbench(1)")
endif()
