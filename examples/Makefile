# The C example controller (docs/protocol.md): `make -C examples` with the system compiler.
CC ?= cc
CFLAGS ?= -O2 -std=c11 -Wall -Wextra -D_POSIX_C_SOURCE=200809L

pp_controller: pp_controller.c
	$(CC) $(CFLAGS) -o $@ $< -lm

.PHONY: clean
clean:
	rm -f pp_controller
