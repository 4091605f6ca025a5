# C examples linking libquad_ffi.a (quad-ffi's static library) through include/quad.h.
#
#   cargo build --release -p quad-ffi     # makes target/release/libquad_ffi.a
#   make -C examples/c                    # C99 builds
#   make -C examples/c cxx                # the same sources compiled as C++
#   make -C examples/c run                # runs both on navlog.csv
#   make -C examples/c sanitize           # ASan + UBSan build and run (host only)
#
# Cross build for the AR.Drone (see .ci/ffi.sh):
#   make -C examples/c CC=arm-linux-gnueabihf-gcc CXX=arm-linux-gnueabihf-g++ \
#        QUAD_LIB=/path/to/armv7-unknown-linux-gnueabihf/release/libquad_ffi.a BUILD=build/arm

CC ?= cc
CXX ?= c++
ROOT := ../..
QUAD_LIB ?= $(ROOT)/target/release/libquad_ffi.a
BUILD ?= build/host
# The link line of quad-ffi/README.md ("Linking"); quad-ffi/tests/link_line.rs checks it
# against `--print native-static-libs`.
QUAD_LDLIBS = -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc

WARN = -Wall -Wextra -Wpedantic -Werror
CFLAGS ?= -O2
CFLAGS += -std=c99 $(WARN) -I$(ROOT)/include
CXXFLAGS ?= -O2
CXXFLAGS += -x c++ -std=c++11 $(WARN) -I$(ROOT)/include
LDFLAGS += -Wl,--gc-sections
SANFLAGS = -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

PROGRAMS = driver_loop minimal

.PHONY: all cxx run sanitize size clean
all: $(PROGRAMS:%=$(BUILD)/%)
cxx: $(PROGRAMS:%=$(BUILD)/%_cxx)

$(BUILD):
	mkdir -p $@

$(BUILD)/%: %.c $(ROOT)/include/quad.h $(QUAD_LIB) | $(BUILD)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $< $(QUAD_LIB) $(QUAD_LDLIBS)

$(BUILD)/%_cxx: %.c $(ROOT)/include/quad.h $(QUAD_LIB) | $(BUILD)
	$(CXX) $(CXXFLAGS) $< -x none $(LDFLAGS) -o $@ $(QUAD_LIB) $(QUAD_LDLIBS)

$(BUILD)/%_san: %.c $(ROOT)/include/quad.h $(QUAD_LIB) | $(BUILD)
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
