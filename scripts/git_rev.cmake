# Writes OUT (git_rev.h) with the source tree's revision, touching it only when it changes.
# An explicit FALLBACK (-DFERRO_GIT_REV=..., the GPU machine's copy) wins: that copy's .git, if
# any, need not match the files it holds.
set(rc 1)
if(NOT FALLBACK)
  execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SRC}
    OUTPUT_VARIABLE rev OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
endif()
if(NOT rc EQUAL 0 OR NOT rev)
  set(rev "${FALLBACK}")
else()
  execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${SRC}
    OUTPUT_VARIABLE dirty OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(dirty)
    set(rev "${rev}+dirty")
  endif()
endif()
if(NOT rev)
  set(rev "unknown")
endif()
set(text "#pragma once\n#define FERRO_GIT_REV \"${rev}\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
