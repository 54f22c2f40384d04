// The Verilated usm_core behind a small C interface for the Rust co-simulation
// (fpga/cosim/src/rtl.rs). Every clock goes through tick(), which also plays
// the quadrature encoder into enc_a/enc_b/enc_z and measures the phase
// difference between the RTL's drive outputs phase_a and phase_b.
#include <cstdint>
#include <memory>

#include "Vusm_core.h"
#include "verilated.h"

namespace {

// x4 quadrature: (A, B) for count mod 4; A leads B going up (00 10 11 01).
const uint8_t QUAD_A[4] = {0, 1, 1, 0};
const uint8_t QUAD_B[4] = {0, 0, 1, 1};

}  // namespace

extern "C" {

// What happened since the last cosim_take (per-chunk fields) and the state now.
struct cosim_stats {
    uint64_t clock;                  // rising edges since construction
    uint64_t b_rises;                // phase_b rising edges with a measured phase
    double phase_sum_deg;            // sum of the measured phases, degrees
    double phase_min_deg;
    double phase_max_deg;
    uint64_t output_edges;           // edges on any of the four phase outputs
    uint64_t last_output_edge_clock; // clock of the last edge on an output (ever)
    uint64_t drive_active_fell_clock;// last clock at which drive_active fell (0: never)
    uint64_t drive_active_rose_clock;
    uint32_t outputs;                // bit 0 phase_a, 1 phase_a_n, 2 phase_b, 3 phase_b_n, 4 drive_active
    int64_t encoder_count;           // the count the pins show now (unwrapped)
    uint64_t encoder_edges;          // quadrature edges played, in total
};

struct cosim {
    VerilatedContext context;
    std::unique_ptr<Vusm_core> top;
    uint64_t clock = 0;
    // Encoder.
    int64_t count = 0;
    int64_t target = 0;
    uint32_t spacing = 8;
    uint64_t last_edge = 0;
    uint64_t encoder_edges = 0;
    bool index_enabled = false;
    int64_t index_at = 0;
    int64_t index_rev = 10000;
    // Phase measurement.
    bool have_a = false;
    uint64_t a_rise = 0;
    uint64_t period = 0;       // the last period of A, clocks
    uint64_t first_a_rise = 0; // A's first rise since the drive started
    uint64_t a_periods = 0;    // A's periods since then
    uint8_t last_outputs = 0;
    // Per-chunk accumulators.
    uint64_t b_rises = 0;
    double phase_sum = 0.0;
    double phase_min = 0.0;
    double phase_max = 0.0;
    uint64_t output_edges = 0;
    uint64_t last_output_edge_clock = 0;
    uint64_t drive_active_fell_clock = 0;
    uint64_t drive_active_rose_clock = 0;

    cosim() : top(new Vusm_core(&context)) {}

    uint8_t outputs() const {
        return (top->phase_a ? 1 : 0) | (top->phase_a_n ? 2 : 0) | (top->phase_b ? 4 : 0) |
               (top->phase_b_n ? 8 : 0) | (top->drive_active ? 16 : 0);
    }

    void set_encoder_pins() {
        const unsigned s = static_cast<unsigned>(count & 3);
        top->enc_a = QUAD_A[s];
        top->enc_b = QUAD_B[s];
        bool z = false;
        if (index_enabled) {
            int64_t r = (count - index_at) % index_rev;
            z = r == 0;
        }
        top->enc_z = z ? 1 : 0;
    }

    void tick() {
        if (count != target && clock - last_edge >= spacing) {
            count += target > count ? 1 : -1;
            last_edge = clock;
            ++encoder_edges;
            set_encoder_pins();
        }
        top->aclk = 1;
        top->eval();
        ++clock;
        observe();
        top->aclk = 0;
        top->eval();
    }

    void observe() {
        const uint8_t now = outputs();
        const uint8_t changed = now ^ last_outputs;
        if (changed == 0) return;
        if (changed & 0x0F) {
            output_edges += __builtin_popcount(changed & 0x0F);
            last_output_edge_clock = clock;
        }
        if (changed & 16) {
            if (now & 16) {
                drive_active_rose_clock = clock;
            } else {
                drive_active_fell_clock = clock;
                have_a = false;
                period = 0;
            }
        }
        if ((changed & 1) && (now & 1)) {
            if (have_a) {
                period = clock - a_rise;
                ++a_periods;
            } else {
                first_a_rise = clock;
                a_periods = 0;
            }
            a_rise = clock;
            have_a = true;
        }
        // The A->B time against the mean period since the drive started: one
        // period is a whole number of clocks, the NCO's period is not, and the
        // mean converges on it (the cocotb suite measures against the exact one).
        if ((changed & 4) && (now & 4) && have_a && a_periods > 0 && clock - a_rise < 2 * period) {
            const double mean_period =
                static_cast<double>(a_rise - first_a_rise) / static_cast<double>(a_periods);
            double phase = 360.0 * static_cast<double>(clock - a_rise) / mean_period;
            if (phase > 180.0) phase -= 360.0;
            if (b_rises == 0 || phase < phase_min) phase_min = phase;
            if (b_rises == 0 || phase > phase_max) phase_max = phase;
            phase_sum += phase;
            ++b_rises;
        }
        last_outputs = now;
    }
};

cosim* cosim_new(uint32_t encoder_spacing_clocks) {
    cosim* c = new cosim();
    c->spacing = encoder_spacing_clocks;
    Vusm_core* t = c->top.get();
    t->aclk = 0;
    t->aresetn = 0;
    t->s_axi_awaddr = 0;
    t->s_axi_awprot = 0;
    t->s_axi_awvalid = 0;
    t->s_axi_wdata = 0;
    t->s_axi_wstrb = 0;
    t->s_axi_wvalid = 0;
    t->s_axi_bready = 0;
    t->s_axi_araddr = 0;
    t->s_axi_arprot = 0;
    t->s_axi_arvalid = 0;
    t->s_axi_rready = 0;
    t->limit_neg = 0;
    t->limit_pos = 0;
    t->home_sw = 0;
    t->drive_fault_n = 1;
    t->estop_n = 1;
    c->set_encoder_pins();
    t->eval();
    c->last_outputs = c->outputs();
    return c;
}

void cosim_free(cosim* c) { delete c; }

uint64_t cosim_clk_hz(void) { return USM_COSIM_CLK_HZ; }

// Holds aresetn low for `clocks` rising edges, then releases it.
void cosim_reset(cosim* c, uint32_t clocks) {
    c->top->aresetn = 0;
    for (uint32_t i = 0; i < clocks; ++i) c->tick();
    c->top->aresetn = 1;
    c->top->eval();
    for (int i = 0; i < 4; ++i) c->tick();
}

uint64_t cosim_clock(cosim* c) { return c->clock; }

void cosim_run(cosim* c, uint64_t clocks) {
    for (uint64_t i = 0; i < clocks; ++i) c->tick();
}

// One AXI4-Lite write, WSTRB 0xF. Returns BRESP, or -1 if the slave did not
// answer within `limit` clocks. *done_clock: the edge that raised BVALID, the
// edge at which the write took effect (docs/fpga-core.md, "Bus").
int cosim_write(cosim* c, uint32_t addr, uint32_t data, uint32_t limit, uint64_t* done_clock) {
    Vusm_core* t = c->top.get();
    t->s_axi_awaddr = addr & 0xFFF;
    t->s_axi_awvalid = 1;
    t->s_axi_wdata = data;
    t->s_axi_wstrb = 0xF;
    t->s_axi_wvalid = 1;
    t->s_axi_bready = 1;
    t->eval();
    bool b_seen = false;
    for (uint32_t n = 0; n < limit; ++n) {
        const bool aw = t->s_axi_awvalid && t->s_axi_awready;
        const bool w = t->s_axi_wvalid && t->s_axi_wready;
        const bool b = t->s_axi_bvalid && t->s_axi_bready;
        const int resp = t->s_axi_bresp;
        c->tick();
        if (aw) t->s_axi_awvalid = 0;
        if (w) t->s_axi_wvalid = 0;
        if (b) {
            t->s_axi_bready = 0;
            t->eval();
            return resp;
        }
        t->eval();
        if (!b_seen && t->s_axi_bvalid) {
            b_seen = true;
            if (done_clock != nullptr) *done_clock = c->clock;
        }
    }
    t->s_axi_awvalid = 0;
    t->s_axi_wvalid = 0;
    t->s_axi_bready = 0;
    t->eval();
    return -1;
}

// One AXI4-Lite read. Returns RRESP, or -1 on no answer within `limit` clocks.
int cosim_read(cosim* c, uint32_t addr, uint32_t* data, uint32_t limit) {
    Vusm_core* t = c->top.get();
    t->s_axi_araddr = addr & 0xFFF;
    t->s_axi_arvalid = 1;
    t->s_axi_rready = 1;
    t->eval();
    for (uint32_t n = 0; n < limit; ++n) {
        const bool ar = t->s_axi_arvalid && t->s_axi_arready;
        const bool r = t->s_axi_rvalid && t->s_axi_rready;
        const uint32_t value = t->s_axi_rdata;
        const int resp = t->s_axi_rresp;
        c->tick();
        if (ar) t->s_axi_arvalid = 0;
        if (r) {
            t->s_axi_rready = 0;
            t->eval();
            *data = value;
            return resp;
        }
        t->eval();
    }
    t->s_axi_arvalid = 0;
    t->s_axi_rready = 0;
    t->eval();
    return -1;
}

void cosim_set_encoder_target(cosim* c, int64_t target) { c->target = target; }

void cosim_set_index(cosim* c, int enabled, int64_t at, int64_t rev) {
    c->index_enabled = enabled != 0 && rev > 0;
    c->index_at = at;
    c->index_rev = rev > 0 ? rev : 1;
    c->set_encoder_pins();
}

// bit 0 limit_neg, 1 limit_pos, 2 home_sw (1 = pressed), 3 drive fault, 4 e-stop
// (1 = asserted; the pins are active low).
void cosim_set_pins(cosim* c, uint32_t bits) {
    Vusm_core* t = c->top.get();
    t->limit_neg = (bits >> 0) & 1;
    t->limit_pos = (bits >> 1) & 1;
    t->home_sw = (bits >> 2) & 1;
    t->drive_fault_n = ((bits >> 3) & 1) ? 0 : 1;
    t->estop_n = ((bits >> 4) & 1) ? 0 : 1;
}

void cosim_take(cosim* c, cosim_stats* s) {
    s->clock = c->clock;
    s->b_rises = c->b_rises;
    s->phase_sum_deg = c->phase_sum;
    s->phase_min_deg = c->phase_min;
    s->phase_max_deg = c->phase_max;
    s->output_edges = c->output_edges;
    s->last_output_edge_clock = c->last_output_edge_clock;
    s->drive_active_fell_clock = c->drive_active_fell_clock;
    s->drive_active_rose_clock = c->drive_active_rose_clock;
    s->outputs = c->outputs();
    s->encoder_count = c->count;
    s->encoder_edges = c->encoder_edges;
    c->b_rises = 0;
    c->phase_sum = 0.0;
    c->phase_min = 0.0;
    c->phase_max = 0.0;
    c->output_edges = 0;
}

}  // extern "C"
