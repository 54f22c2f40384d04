// usm_drive: the two-phase drive generator.
//
// A 32-bit phase accumulator (NCO) advances by INC = round(f * 2^32 / CLK_HZ)
// every clock, f = DRIVE_FREQUENCY_HZ limited to [F_MIN_HZ, F_MAX_HZ].
// Phase A is high for the first half of the accumulator turn (it rises when
// the accumulator wraps); phase B is the same square wave delayed by OFF =
// round(phi * 2^32 / 360) accumulator units, phi = PHASE_COMMAND (signed
// Q16.16 degrees) limited to +-90 deg: a positive command makes B lag A
// (A's rising edge comes phi/360 of a period before B's).
//
// Updates, glitch-free:
// - A new frequency (its increment ready about 24 clocks after the register
//   write: a limit pipeline and a serial multiply) is loaded at A's period
//   boundary, the accumulator wrap: phase-continuous, every A period is at
//   one frequency (the first at a new one starts from the accumulator's
//   remainder, less than one old increment).
// - A new phase is taken once per period of B, at B's 90 deg point (middle of
//   its high half), and applied in two halves: half the step there and the
//   rest at B's 270 deg point (middle of its low half). Each half step moves
//   B by at most 90 deg from the middle of a half period, so no high or low
//   pulse of B is shorter than a quarter period, whatever the step (even
//   -90 -> +90); A is never touched. The full command is in effect at most
//   1.5 periods of B (plus 2 clocks) after the offset is ready, about 30
//   clocks after the register write (a limit pipeline and a serial multiply).
//
// When `run` is low (drive disabled or a fault latched or being latched) all
// four outputs are low from the next clock edge (`run` gates the output
// registers directly). When it rises, the generator restarts with the
// current frequency and phase, A high first, from accumulator INC/2 (half a
// step: the edges of A and B then fall on the clock nearest their exact
// times, not the next one, so the phase error averages to zero; it stays
// under one clock per edge pair), and the outputs start 4 clocks later (plus
// DEAD_CLKS for the first rising edge).
//
// Outputs are registered. Complements: pa_n = ~pa etc. when DEAD_CLKS = 0;
// otherwise each output's rising edge is delayed by DEAD_CLKS clocks after
// its partner falls (dead time; phase differences are unchanged, since A and
// B rising edges are delayed alike).
`default_nettype none
module usm_drive #(
    parameter CLK_HZ = 100000000,
    parameter F_MIN_HZ = 1000,
    parameter F_MAX_HZ = 200000,
    parameter DEAD_CLKS = 0,
    parameter FREQ_RESET_HZ = 51500
) (
    input  wire        clk,
    input  wire        rst,
    input  wire        run,
    input  wire [31:0] freq_hz,
    input  wire [31:0] phase_q16,
    output reg         pa,
    output reg         pa_n,
    output reg         pb,
    output reg         pb_n
);
    // Number of significant bits of a constant (a constant function).
    function integer bits72;
        input [71:0] v;
        integer i;
        begin
            bits72 = 1;
            for (i = 0; i < 72; i = i + 1)
                if (v[i])
                    bits72 = i + 1;
        end
    endfunction

    // ---- frequency -> accumulator increment ------------------------------
    localparam FW = $clog2(F_MAX_HZ + 1);
    localparam integer CLK_I = CLK_HZ;
    localparam integer FRESET_I = FREQ_RESET_HZ;
    localparam [31:0] CLK_U = CLK_I[31:0];
    localparam [31:0] FRESET_U = FRESET_I[31:0];
    /* verilator lint_off WIDTHCONCAT */
    localparam [71:0] CLK_W = {40'd0, CLK_U};
    localparam [71:0] FRESET_W = {40'd0, FRESET_U};
    /* verilator lint_on WIDTHCONCAT */
    // INC = round(f * K_INC / 2^24), K_INC = round(2^56 / CLK_HZ): K's
    // rounding costs at most f / 2^25 < 0.01 of an INC step.
    localparam [71:0] K_INC_W = ((72'd1 << 56) + CLK_W / 72'd2) / CLK_W;   // 2^56 / CLK_HZ
    localparam KW_INC = bits72(K_INC_W);
    localparam [KW_INC-1:0] K_INC = K_INC_W[KW_INC-1:0];
    localparam [71:0] INC_RESET_W = ((72'd1 << 32) * FRESET_W + CLK_W / 72'd2) / CLK_W;
    localparam [31:0] INC_RESET = INC_RESET_W[31:0];
    localparam [31:0] FMIN = F_MIN_HZ;
    localparam [31:0] FMAX = F_MAX_HZ;

    // Pipelined (one carry chain per clock): the limit compares, the limited
    // frequency, then the multiply when it differs from the last one.
    localparam [FW-1:0] FMIN_W = FMIN[FW-1:0];
    localparam [FW-1:0] FMAX_W = FMAX[FW-1:0];
    reg           f_low, f_high;
    reg  [FW-1:0] f_raw;
    reg  [FW-1:0] f_op;
    reg  [FW-1:0] f_last;
    wire          f_busy, f_done;
    wire [31:0]   inc_y;
    reg  [31:0]   inc_cmd;
    reg           f_start;  // f_last holds the operand of the multiply it starts
    wire          f_go = !f_busy && !f_start && (f_op != f_last);

    usm_mul_const #(.AW(FW), .KW(KW_INC), .K(K_INC), .SHIFT(24), .RW(32)) u_inc (
        .clk(clk), .rst(rst), .start(f_start), .a(f_last),
        .busy(f_busy), .done(f_done), .y(inc_y)
    );

    always @(posedge clk) begin
        if (rst) begin
            f_low <= 1'b0;
            f_high <= 1'b0;
            f_raw <= {FW{1'b0}};
            f_op <= {FW{1'b0}};
            f_last <= {FW{1'b0}};
            f_start <= 1'b0;
            inc_cmd <= INC_RESET;
        end else begin
            f_low <= freq_hz < FMIN;
            f_high <= freq_hz > FMAX;
            f_raw <= freq_hz[FW-1:0];
            f_op <= f_low ? FMIN_W : (f_high ? FMAX_W : f_raw);
            f_start <= f_go;
            if (f_go)
                f_last <= f_op;
            if (f_done)
                inc_cmd <= inc_y;
        end
    end

    // ---- phase command -> accumulator offset -----------------------------
    localparam signed [31:0] PHASE_MAX = 32'sd5898240;     // +90 deg in Q16.16
    localparam signed [31:0] PHASE_MIN = -32'sd5898240;    // -90 deg
    localparam [63:0] K_OFF_W = ((64'd1 << 36) + 64'd180) / 64'd360; // 2^36 / 360
    localparam [27:0] K_OFF = K_OFF_W[27:0];

    // Pipelined: limit to +-90 deg (fits 24 bits signed), then sign and
    // magnitude (23 bits), then the multiply when it differs from the last.
    wire signed [31:0] p_in = phase_q16;
    reg         p_high, p_low;
    reg  [23:0] p_raw;
    reg  [23:0] p_clamped;
    wire [22:0] p_neg_abs = ~p_clamped[22:0] + 23'd1;
    reg  [23:0] p_op;       // {sign, magnitude}

    reg  [23:0] p_last;
    wire        p_busy, p_done;
    wire [31:0] off_y;
    reg  [31:0] off_cmd;
    reg         p_start;    // p_last holds the operand of the multiply it starts
    wire        p_go = !p_busy && !p_start && (p_op != p_last);

    // off = round(|phi_q16| * K_OFF / 2^20), K_OFF = round(2^36 / 360):
    // round(|phi| deg * 2^32 / 360) within 3 units of 2^-32 turn (K's rounding)
    usm_mul_const #(.AW(23), .KW(28), .K(K_OFF), .SHIFT(20), .RW(32)) u_off (
        .clk(clk), .rst(rst), .start(p_start), .a(p_last[22:0]),
        .busy(p_busy), .done(p_done), .y(off_y)
    );

    always @(posedge clk) begin
        if (rst) begin
            p_high <= 1'b0;
            p_low <= 1'b0;
            p_raw <= 24'd0;
            p_clamped <= 24'd0;
            p_op <= 24'd0;
            p_last <= 24'd0;
            p_start <= 1'b0;
            off_cmd <= 32'd0;
        end else begin
            p_high <= p_in > PHASE_MAX;
            p_low <= p_in < PHASE_MIN;
            p_raw <= phase_q16[23:0];
            p_clamped <= p_high ? PHASE_MAX[23:0] : (p_low ? PHASE_MIN[23:0] : p_raw);
            p_op <= p_clamped[23] ? {1'b1, p_neg_abs} : {1'b0, p_clamped[22:0]};
            p_start <= p_go;
            if (p_go)
                p_last <= p_op;
            if (p_done)
                off_cmd <= p_last[23] ? (~off_y + 32'd1) : off_y;
        end
    end

    // ---- the NCO and the two phases --------------------------------------
    reg  [31:0] acc, inc, off, tgt;
    reg  [31:0] mid, cmd_q; // off + (off_cmd - off)/2 and off_cmd, a clock ago
    reg         stage;      // 0: waiting for B's 90 deg point; 1: for its 270
    reg  [1:0]  qb_q, qb_prev; // B's quadrant, registered, and a clock before

    wire [32:0] acc_sum = {1'b0, acc} + {1'b0, inc};
    /* verilator lint_off UNUSEDSIGNAL */
    wire [31:0] pbv = acc - off;
    wire [1:0]  qb = pbv[31:30];
    wire        ga = ~acc[31];
    wire        gb = ~pbv[31];
    wire [32:0] d = {off_cmd[31], off_cmd} - {off[31], off};
    /* verilator lint_on UNUSEDSIGNAL */
    wire [31:0] half = d[32:1];
    // Crossings are seen a clock late (the quadrant is registered: one carry
    // chain per clock); after an update the stale quadrant cannot make a
    // false crossing of the kind the stage waits for.
    wire        cross90 = (qb_prev == 2'd0) && (qb_q == 2'd1);
    wire        cross270 = (qb_prev == 2'd2) && (qb_q == 2'd3);

    // The midpoint is registered (one carry chain per clock); off never
    // changes on two consecutive clocks, so mid and cmd_q agree with off
    // whenever they are used.
    always @(posedge clk) begin
        if (rst) begin
            mid <= 32'd0;
            cmd_q <= 32'd0;
        end else begin
            mid <= off + half;
            cmd_q <= off_cmd;
        end
    end

    // `run` gates the output registers directly (the drive goes off on the
    // edge it falls); the generator's own state follows it a clock later
    // (run_q: a short, registered net with a wide fanout).
    reg  run_q;
    wire hold = rst || !run_q;

    always @(posedge clk)
        run_q <= !rst && run;

    always @(posedge clk) begin
        if (hold) begin
            acc <= {1'b0, inc_cmd[31:1]};
            inc <= inc_cmd;
            off <= off_cmd;
            tgt <= off_cmd;
            stage <= 1'b0;
            qb_q <= qb;
            qb_prev <= qb;
        end else begin
            acc <= acc_sum[31:0];
            if (acc_sum[32])
                inc <= inc_cmd;
            qb_q <= qb;
            qb_prev <= qb_q;
            if (!stage) begin
                if (cross90 && (cmd_q != off)) begin
                    off <= mid;
                    tgt <= cmd_q;
                    stage <= 1'b1;
                end
            end else if (cross270) begin
                off <= tgt;
                stage <= 1'b0;
            end
        end
    end

    // ---- dead time and output registers ----------------------------------
    localparam DW = (DEAD_CLKS > 0) ? $clog2(DEAD_CLKS + 1) : 1;
    localparam integer DEAD_I = DEAD_CLKS;
    localparam integer ONE_I = (DEAD_CLKS > 0) ? 1 : 0;
    localparam [DW-1:0] DEAD = DEAD_I[DW-1:0];
    localparam [DW-1:0] ONE = ONE_I[DW-1:0];

    // The two square waves, registered (B's is the end of a carry chain);
    // A and B are delayed alike, so the phase difference is unchanged.
    reg          ga_q, gb_q;
    reg          ga_d, gb_d;
    reg [DW-1:0] ca, cb;      // clocks the level has held before this one (saturating)

    always @(posedge clk) begin
        ga_q <= ga;
        gb_q <= gb;
    end

    /* verilator lint_off UNSIGNED */
    wire oka = (ga_q == ga_d) ? (ca >= DEAD) : (DEAD_CLKS == 0);
    wire okb = (gb_q == gb_d) ? (cb >= DEAD) : (DEAD_CLKS == 0);
    /* verilator lint_on UNSIGNED */

    /* verilator lint_off UNSIGNED */
    always @(posedge clk) begin
        ga_d <= ga_q;
        gb_d <= gb_q;
        if (hold) begin
            ca <= {DW{1'b0}};
            cb <= {DW{1'b0}};
        end else begin
            ca <= (ga_q != ga_d) ? ONE : ((ca < DEAD) ? ca + 1'b1 : ca);
            cb <= (gb_q != gb_d) ? ONE : ((cb < DEAD) ? cb + 1'b1 : cb);
        end
    end
    /* verilator lint_on UNSIGNED */

    // After `run` rises the outputs stay low for 3 clocks, until the
    // restarted generator has reached ga_q / gb_q: no stale level from before
    // the stop can make a short first pulse, however briefly `run` was low.
    reg [1:0] warm;

    always @(posedge clk) begin
        if (rst || !run)
            warm <= 2'd0;
        else if (warm != 2'd3)
            warm <= warm + 2'd1;
    end

    always @(posedge clk) begin
        if (rst || !run || warm != 2'd3) begin
            pa <= 1'b0;
            pa_n <= 1'b0;
            pb <= 1'b0;
            pb_n <= 1'b0;
        end else begin
            pa <= ga_q & oka;
            pa_n <= ~ga_q & oka;
            pb <= gb_q & okb;
            pb_n <= ~gb_q & okb;
        end
    end
endmodule
`default_nettype wire
