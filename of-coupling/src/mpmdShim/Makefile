# Built by of-coupling/Allwmake: make -C src/mpmdShim LIBBIN=<dir>
LIBBIN ?= ../../build/lib
CC = mpicc
CFLAGS = -O2 -fPIC -Wall -Wextra -std=c99 -pthread

$(LIBBIN)/libfoamdemMpmd.so: mpmdShim.c
	@mkdir -p $(LIBBIN)
	$(CC) $(CFLAGS) -shared -o $@ $<
