# Wraps a source file in a C++ raw string literal (-DIN=... -DOUT=...).
file(READ ${IN} text)
file(WRITE ${OUT} "R\"quadsmc_src(${text})quadsmc_src\"\n")
