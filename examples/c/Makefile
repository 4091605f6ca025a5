# C examples linking libquad_ffi.a (quad-ffi's static library) through quad-ffi/include/quad.h.
#
#   cargo build --release -p quad-ffi     # makes $CARGO_TARGET_DIR/release/libquad_ffi.a
#   make -C examples/c                    # C99 builds
#   make -C examples/c cxx                # the same sources compiled as C++
#   make -C examples/c run                # runs both on navlog.csv
#   make -C examples/c sanitize           # ASan + UBSan build and run (host only)
#
# The drones' no_std firmware library (quad-ffi/README.md, "The drones"; .ci/ffi.sh), built as
# the driver is built, e.g. the AR.Drone 1 (C++, ARMv5TE soft float):
#   bash quad-ffi/firmware.sh ardrone1 build/ardrone1
#   make -C examples/c cxx QUAD_LIB=$PWD/build/ardrone1/libquad_ffi.a QUAD_LDLIBS= \
#        CC=arm-linux-gnueabi-gcc CXX=arm-linux-gnueabi-g++ CFLAGS="-O2 -march=armv5te" \
#        CXXFLAGS="-O2 -march=armv5te" BUILD=build/ardrone1

CC ?= cc
CXX ?= c++
ROOT := ../..
QUAD_INCLUDE := $(ROOT)/quad-ffi/include
QUAD_LIB ?= $(or $(CARGO_TARGET_DIR),$(ROOT)/target)/release/libquad_ffi.a
BUILD ?= build/host
# The link line of quad-ffi/README.md ("Linking") for the desktop (std) library;
# quad-ffi/tests/link_line.rs checks it against `--print native-static-libs`. The firmware
# library needs none (`QUAD_LDLIBS=`): only the C library's malloc, free and mem* functions.
QUAD_LDLIBS = -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc

WARN = -Wall -Wextra -Wpedantic -Werror
CFLAGS ?= -O2
override CFLAGS += -std=c99 $(WARN) -I$(QUAD_INCLUDE)
CXXFLAGS ?= -O2
override CXXFLAGS += -x c++ -std=c++11 $(WARN) -I$(QUAD_INCLUDE)
override LDFLAGS += -Wl,--gc-sections
SANFLAGS = -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

PROGRAMS = driver_loop minimal step_count

.PHONY: all cxx run sanitize size clean
all: $(PROGRAMS:%=$(BUILD)/%)
cxx: $(PROGRAMS:%=$(BUILD)/%_cxx)

$(BUILD):
	mkdir -p $@

# Without the library, say what is missing (instead of make's "No rule to make target").
$(QUAD_LIB):
	@echo "examples/c: the static library $(QUAD_LIB) does not exist." >&2
	@echo "  Build it first: cargo build --release -p quad-ffi (from the repository root)," >&2
	@echo "  or bash quad-ffi/firmware.sh ardrone1|ardrone2|armhf OUT_DIR for a drone," >&2
	@echo "  or pass QUAD_LIB=/path/to/libquad_ffi.a." >&2
	@exit 1

$(BUILD)/%: %.c $(QUAD_INCLUDE)/quad.h $(QUAD_LIB) | $(BUILD)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $< $(QUAD_LIB) $(QUAD_LDLIBS)

$(BUILD)/%_cxx: %.c $(QUAD_INCLUDE)/quad.h $(QUAD_LIB) | $(BUILD)
	$(CXX) $(CXXFLAGS) $< -x none $(LDFLAGS) -o $@ $(QUAD_LIB) $(QUAD_LDLIBS)

$(BUILD)/%_san: %.c $(QUAD_INCLUDE)/quad.h $(QUAD_LIB) | $(BUILD)
	$(CC) $(CFLAGS) $(SANFLAGS) -o $@ $< $(QUAD_LIB) $(QUAD_LDLIBS)

# The empty program that `size` compares against (what the C runtime alone costs).
$(BUILD)/empty: | $(BUILD)
	printf 'int main(void) { return 0; }\n' | $(CC) $(CFLAGS) $(LDFLAGS) -x c -o $@ -

run: all
	$(BUILD)/minimal
	$(BUILD)/driver_loop navlog.csv | tail -n 3

sanitize: $(PROGRAMS:%=$(BUILD)/%_san)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 $(BUILD)/minimal_san
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 $(BUILD)/driver_loop_san navlog.csv > $(BUILD)/driver_loop_san.out
	tail -n 2 $(BUILD)/driver_loop_san.out

clean:
	rm -rf build
