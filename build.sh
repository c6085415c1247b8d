#!/usr/bin/env bash
# KneeLoad build and task runner. Idempotent: every step checks before it installs.
#
#   bash build.sh            build the native CLI and the offline page (dist/kneeload.html, dist/web/)
#   bash build.sh demo       build everything, run the CLI on the demo child (out/demo-child/), then
#                            print the page's file:// address and serve dist/ on http://127.0.0.1:8642
#                            (the demo child is one click away: "Load demo child"); Ctrl-C stops it.
#                            KNEELOAD_NO_SERVE=1 skips the server.
#   bash build.sh page       build the offline page only
#   bash build.sh test       the gates (rustfmt, no line over 140 characters, clippy -D warnings
#                            natively and for wasm32, rustdoc's links), then build and run every
#                            test: native, wasm in headless Chrome and Firefox, the scripts' type
#                            check, the page end to end (what .ci/run runs)
#   bash build.sh gates      the gates alone
#   bash build.sh typecheck  build the page, then type-check every script (TypeScript on its JSDoc)
#   bash build.sh bench      benchmark the native pipeline and both QP solvers on the demo child
#   bash build.sh bench-web  benchmark the page in headless Chromium: worker us/frame, time to the
#                            first plot, size of dist/kneeload.html
#   bash build.sh validate   compare the model with OpenSim's static optimisation and joint reactions
#                            of its subject01 walking example (../shared/data/subject01-walk beside
#                            the clone): one table per muscle strength set, the defaults last; last
#                            line: validate_knee_rmse_bw=<max of legs> validate_knee_r=<min>
#                            validate_exact_pct=<min>
#   bash build.sh screenshots  the README's pictures of the page (docs/img/results-*.png)
#   bash build.sh bench-mas  time the 420-simulation attachment-site study on the demo child natively
#                            (release CLI) and in the page (headless Chromium, the pool of workers);
#                            last line: mas_native_seconds=<median> mas_page_seconds=<median>
#
# Needs the Rust toolchain (rustup) and Node.js with npm; it installs, when missing, the
# wasm32-unknown-unknown target, wasm-bindgen-cli (the version Cargo.lock pins), the npm
# devDependencies (binaryen's wasm-opt, playwright-core, puppeteer-core) and, for tests and
# benchmarks, Debian's chromium, chromium-driver and firefox-esr.
set -euo pipefail
cd "$(dirname "$0")"

TARGET_DIR="${CARGO_TARGET_DIR:-target}"
WASM_TARGET=wasm32-unknown-unknown

setup() {
    if ! command -v cargo >/dev/null 2>&1; then
        if [ -x "$HOME/.cargo/bin/cargo" ]; then
            export PATH="$HOME/.cargo/bin:$PATH"
        else
            echo "cargo not found: install the Rust toolchain (https://rustup.rs) and rerun" >&2
            exit 1
        fi
    fi
}

setup_web() {
    setup
    export PATH="$HOME/.cargo/bin:$PWD/node_modules/.bin:$PATH"
    if ! rustup target list --installed | grep -qx "$WASM_TARGET"; then
        rustup target add "$WASM_TARGET"
    fi
    local wb
    wb=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"/\1/p')
    if [ "$(wasm-bindgen --version 2>/dev/null)" != "wasm-bindgen $wb" ]; then
        # No --locked: the CLI's own lockfile names a crate version the registry may lack.
        cargo install wasm-bindgen-cli --version "$wb" --force
    fi
    if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
        if command -v apt-get >/dev/null 2>&1; then
            apt-get update && apt-get install -y nodejs npm
        else
            echo "node and npm not found: install Node.js and rerun" >&2
            exit 1
        fi
    fi
    # npm ci when node_modules is missing or older than the lockfile.
    if [ ! -x node_modules/.bin/wasm-opt ] || [ ! -f node_modules/.package-lock.json ] \
        || [ package-lock.json -nt node_modules/.package-lock.json ]; then
        npm ci --no-audit --no-fund
    fi
}

setup_browser() {
    if [ ! -x /usr/bin/chromium ] || [ ! -x /usr/bin/chromedriver ] || [ ! -x /usr/bin/firefox-esr ]; then
        apt-get update
        apt-get install -y chromium chromium-driver firefox-esr
    fi
    # wasm-pack runs the wasm tests (with the wasm-bindgen on PATH, Debian's chromedriver and
    # geckodriver from crates.io, which Debian does not package, so it downloads nothing itself).
    if ! command -v wasm-pack >/dev/null 2>&1; then
        cargo install wasm-pack --locked
    fi
    if ! command -v geckodriver >/dev/null 2>&1; then
        cargo install geckodriver --locked
    fi
}

build_native() {
    setup
    cargo build --release --locked --bin kneeload
}

# No line over 140 characters (rustfmt.toml's max_width) in any tracked Rust, JavaScript or shell
# file but the data (fixtures/, tests/data/, crate/data/): rustfmt leaves long string literals and
# comments as they are, and nothing formats the scripts, so this holds them all to the house width.
# Characters, not bytes (python3: awk counts bytes in some locales, and "×BW" is wider in bytes).
line_lengths() {
    git ls-files -z -- '*.rs' '*.js' '*.sh' ':!fixtures/' ':!tests/data/' ':!crate/data/' | python3 -c '
import sys
long = 0
for name in sys.stdin.read().split("\0"):
    if name:
        with open(name, encoding="utf-8") as f:
            for n, line in enumerate(f, 1):
                width = len(line.rstrip("\n"))
                if width > 140:
                    print(f"{name}:{n}: {width} characters", file=sys.stderr)
                    long += 1
if long:
    sys.exit(f"{long} line(s) over 140 characters: split the string (Rust: a \\ continuation after a space) or rewrap the comment")
'
}

# The gates that keep the code as it is written (build.sh test runs them first): rustfmt's
# layout (rustfmt.toml), no line over 140 characters (line_lengths), clippy with warnings as
# errors on every target natively and for wasm32 (lib.rs also warns on undocumented public
# items), and rustdoc refusing a broken link in the docs, so a lint, a missing doc, a long line
# or a link to a moved item fails the test.
gates() {
    setup_web
    local c
    for c in rustfmt clippy; do
        if ! cargo "$([ $c = rustfmt ] && echo fmt || echo clippy)" --version >/dev/null 2>&1; then
            rustup component add "$c"
        fi
    done
    cargo fmt --all --check
    line_lengths
    # The workspace natively (the product and its database converter, crate/convert); for wasm32
    # the product alone (the converter is a native tool).
    cargo clippy --workspace --all-targets --locked -- -D warnings
    cargo clippy --all-targets --locked --target "$WASM_TARGET" -- -D warnings
    RUSTDOCFLAGS="-D rustdoc::broken_intra_doc_links" cargo doc --workspace --no-deps --lib --locked
}

# Every script of the page, its worker, its build and its tests is type-checked by TypeScript
# from its JSDoc (www/tsconfig*.json, tests/e2e/tsconfig.json; the library's exports as
# wasm-bindgen declares them in pkg/kneeload.d.ts, so a renamed export or a misspelt worker
# command fails), and each says so to editors with `// @ts-check`.
typecheck() {
    setup_web
    local f missing=0
    for f in www/*.js www/panels/*.js tests/e2e/*.js; do
        if ! head -1 "$f" | grep -qx '// @ts-check'; then
            echo "$f: the first line must be // @ts-check" >&2
            missing=1
        fi
    done
    [ "$missing" = 0 ]
    npm run -s typecheck
}

# The wasm library, wasm-bindgen's no-modules glue, wasm-opt from npm's binaryen (never Debian's:
# its wasm-opt 108 breaks wasm-bindgen output), then the page.
build_page() {
    setup_web
    cargo build --release --locked --lib --target "$WASM_TARGET"
    rm -rf pkg
    wasm-bindgen --target no-modules --out-dir pkg "$TARGET_DIR/$WASM_TARGET/release/kneeload.wasm"
    node_modules/.bin/wasm-opt -O3 --strip-debug --strip-producers pkg/kneeload_bg.wasm -o pkg/kneeload_bg.wasm
    node www/build-page.js pkg dist
}

serve() {
    local url
    url="file://$PWD/dist/kneeload.html"
    echo
    echo "The page: $url"
    echo "  (one self-contained file: copy it anywhere, double-click it; click \"Load demo child\","
    echo "   or open $url#demo to load it at once)"
    if [ -n "${KNEELOAD_NO_SERVE:-}" ]; then
        return
    fi
    if command -v xdg-open >/dev/null 2>&1 && [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
        xdg-open "$url" >/dev/null 2>&1 || true
    fi
    if command -v python3 >/dev/null 2>&1; then
        echo "Also served (intranet layout) at http://127.0.0.1:8642/web/ and" \
            "http://127.0.0.1:8642/kneeload.html ; Ctrl-C stops the server."
        exec python3 -m http.server 8642 --bind 127.0.0.1 --directory dist
    fi
}

case "${1:-build}" in
    build)
        build_native
        build_page
        ;;
    page)
        build_page
        ;;
    demo)
        build_native
        "$TARGET_DIR/release/kneeload" run fixtures/demo-child --out out/demo-child --force
        build_page
        serve
        ;;
    test)
        gates
        build_native
        cargo test --workspace --locked --no-fail-fast
        setup_web
        setup_browser
        # The library through wasm in headless Chrome (flags in webdriver.json) and Firefox, as
        # researchers run wasm tests: every test target is built for wasm32 from the root (the
        # native-only test files and the CLI compile to nothing there) and tests/web*.rs run; the
        # second browser reuses the first one's build.
        wasm-pack test --headless --chrome --release --chromedriver /usr/bin/chromedriver -- --locked
        wasm-pack test --headless --firefox --release --geckodriver "$(command -v geckodriver)" -- --locked
        build_page
        typecheck
        # The page end to end against the CLI's files.
        "$TARGET_DIR/release/kneeload" run fixtures/demo-child --out out/e2e/cli --force
        "$TARGET_DIR/release/kneeload" run fixtures/demo-child/kneeload-plates.json --out out/e2e/cli-plates --force
        "$TARGET_DIR/release/kneeload" run fixtures/demo-child --muscle-strength study --out out/e2e/cli-study --force
        "$TARGET_DIR/release/kneeload" sensitivity mas fixtures/demo-child --out out/e2e/cli-mas --force
        "$TARGET_DIR/release/kneeload" sensitivity grf fixtures/demo-child/kneeload-plates.json --out out/e2e/cli-grf --force
        "$TARGET_DIR/release/kneeload" analyse fixtures/demo-child --out out/e2e/cli-analyse --force
        "$TARGET_DIR/release/kneeload" whatif fixtures/demo-child --out out/e2e/cli-whatif --force \
            --procedure "anteromedial tibial tubercle transfer" --side right
        node --test tests/e2e/
        ;;
    gates)
        gates
        ;;
    typecheck)
        build_page
        typecheck
        ;;
    bench)
        build_native
        "$TARGET_DIR/release/kneeload" bench fixtures/demo-child
        "$TARGET_DIR/release/kneeload" bench fixtures/demo-child/kneeload-plates.json
        # kneeload batch on a session of 20 trials: the demo child's squats and, when ../shared
        # has it, OpenSim's subject01 walk.
        "$TARGET_DIR/release/kneeload" bench fixtures/demo-child/kneeload-plates.json --batch 20 --repeats 3
        if [ -d ../shared/data/subject01-walk ]; then
            "$TARGET_DIR/release/kneeload" bench fixtures/subject01-walk --batch 20 --repeats 3
        fi
        ;;
    validate)
        build_native
        reference=../shared/data/subject01-walk/reference_SO_JR
        if [ ! -d "$reference" ]; then
            echo "validate needs OpenSim's subject01 example at $reference (../shared beside the clone)" >&2
            exit 1
        fi
        "$TARGET_DIR/release/kneeload" validate fixtures/subject01-walk --reference "$reference" --every-strength-set \
            --out out/validate --force
        ;;
    bench-web)
        build_page
        setup_browser
        node tests/e2e/bench.js
        ;;
    screenshots)
        build_page
        setup_browser
        node tests/e2e/screenshots.js
        ;;
    bench-mas)
        build_native
        build_page
        setup_browser
        node tests/e2e/bench-mas.js "$TARGET_DIR/release/kneeload"
        ;;
    *)
        echo "usage: bash build.sh [build|page|demo|test|gates|validate|bench|bench-web|bench-mas]" >&2
        exit 2
        ;;
esac
