// usm_core: the usm encoder/drive core, register map 1.1
// (docs/fpga-registers.md; design notes in docs/fpga-core.md).
//
// One clock domain: aclk, CLK_HZ Hz (must be a whole number of MHz, the
// watchdog's microsecond base). aresetn: AXI's active-low reset, sampled on
// aclk (registered once, so the core leaves reset one clock after aresetn
// rises; the AXI ready outputs stay low until then); resets everything to the
// documented reset values. The registered reset also starts high at
// configuration (an initial value), so the core is in reset at power-up.
//
// Pins (all asynchronous inputs go through two-flop synchronisers):
//   enc_a, enc_b, enc_z    quadrature encoder and index (active high),
//                          ENC_FILTER_CLKS glitch filter
//   limit_neg, limit_pos,  switches, 1 = pressed (INPUTS bits 0, 1, 2),
//   home_sw                SWITCH_DEBOUNCE_CLKS filter (1 = none: the map's
//                          "levels as read, not debounced")
//   drive_fault_n          power-stage fault, active low (a cut wire faults)
//   estop_n                emergency stop, active low; both latch DRIVE_FAULT,
//                          FAULT_FILTER_CLKS filter
//   phase_a, phase_a_n,    the two drive phases and their complements, all
//   phase_b, phase_b_n     low while the drive is not active
//   drive_active           STATUS.DRIVE_ACTIVE, registered (gate driver enable)
`default_nettype none
module usm_core #(
    parameter CLK_HZ = 100000000,
    parameter ENC_FILTER_CLKS = 8,
    parameter SWITCH_DEBOUNCE_CLKS = 1,
    parameter FAULT_FILTER_CLKS = 4,
    parameter DEAD_CLKS = 0,
    parameter F_MIN_HZ = 1000,
    parameter F_MAX_HZ = 200000,
    parameter [15:0] VERSION_MINOR = 16'd1
) (
    input  wire        aclk,
    input  wire        aresetn,

    input  wire [11:0] s_axi_awaddr,
    input  wire [2:0]  s_axi_awprot,
    input  wire        s_axi_awvalid,
    output wire        s_axi_awready,
    input  wire [31:0] s_axi_wdata,
    input  wire [3:0]  s_axi_wstrb,
    input  wire        s_axi_wvalid,
    output wire        s_axi_wready,
    output wire [1:0]  s_axi_bresp,
    output wire        s_axi_bvalid,
    input  wire        s_axi_bready,
    input  wire [11:0] s_axi_araddr,
    input  wire [2:0]  s_axi_arprot,
    input  wire        s_axi_arvalid,
    output wire        s_axi_arready,
    output wire [31:0] s_axi_rdata,
    output wire [1:0]  s_axi_rresp,
    output wire        s_axi_rvalid,
    input  wire        s_axi_rready,

    input  wire        enc_a,
    input  wire        enc_b,
    input  wire        enc_z,
    input  wire        limit_neg,
    input  wire        limit_pos,
    input  wire        home_sw,
    input  wire        drive_fault_n,
    input  wire        estop_n,

    output wire        phase_a,
    output wire        phase_a_n,
    output wire        phase_b,
    output wire        phase_b_n,
    output reg         drive_active
);
    // ---- parameter checks (an unknown module stops elaboration) -----------
    generate
        if (CLK_HZ % 1000000 != 0 || CLK_HZ < 1000000) begin : bad_clk
            usm_error_CLK_HZ_must_be_a_whole_number_of_MHz u_error ();
        end
        if (F_MIN_HZ < 1 || F_MAX_HZ < F_MIN_HZ || F_MAX_HZ > CLK_HZ / 8) begin : bad_freq
            usm_error_need_1_le_F_MIN_HZ_le_F_MAX_HZ_le_CLK_HZ_div_8 u_error ();
        end
        if (ENC_FILTER_CLKS < 1 || SWITCH_DEBOUNCE_CLKS < 1 || FAULT_FILTER_CLKS < 1) begin : bad_filter
            usm_error_filters_need_at_least_1_clock u_error ();
        end
    endgenerate

    reg rst = 1'b1;

    always @(posedge aclk)
        rst <= !aresetn;

    // ---- inputs -------------------------------------------------------------
    wire [7:0] pins = {!estop_n, !drive_fault_n, home_sw, limit_pos, limit_neg, enc_z, enc_b, enc_a};
    wire [7:0] pins_s;

    usm_sync #(.WIDTH(8)) u_sync (.clk(aclk), .rst(rst), .d(pins), .q(pins_s));

    wire [2:0] switches;
    usm_filter #(.CLKS(SWITCH_DEBOUNCE_CLKS)) u_lim_n (.clk(aclk), .rst(rst), .in(pins_s[3]), .out(switches[0]));
    usm_filter #(.CLKS(SWITCH_DEBOUNCE_CLKS)) u_lim_p (.clk(aclk), .rst(rst), .in(pins_s[4]), .out(switches[1]));
    usm_filter #(.CLKS(SWITCH_DEBOUNCE_CLKS)) u_home  (.clk(aclk), .rst(rst), .in(pins_s[5]), .out(switches[2]));

    wire drive_fault_f, estop_f;
    usm_filter #(.CLKS(FAULT_FILTER_CLKS)) u_dflt (.clk(aclk), .rst(rst), .in(pins_s[6]), .out(drive_fault_f));
    usm_filter #(.CLKS(FAULT_FILTER_CLKS)) u_estp (.clk(aclk), .rst(rst), .in(pins_s[7]), .out(estop_f));

    // ---- encoder --------------------------------------------------------------
    wire [31:0] count, index_count, index_events;
    wire        enc_illegal;

    usm_quad #(.FILTER_CLKS(ENC_FILTER_CLKS)) u_quad (
        .clk(aclk), .rst(rst), .a(pins_s[0]), .b(pins_s[1]), .z(pins_s[2]),
        .count(count), .index_count(index_count), .index_events(index_events),
        .illegal(enc_illegal)
    );

    // ---- registers --------------------------------------------------------------
    wire        drive_enable, watchdog_enable, fault_clear, kick;
    wire [31:0] phase_command, drive_frequency, watchdog_timeout, watchdog_kick;
    wire [3:0]  status;

    usm_regs #(
        .VERSION_VALUE({16'd1, VERSION_MINOR}),
        .FREQ_RESET(32'd51500),
        .TIMEOUT_RESET(32'd10000)
    ) u_regs (
        .aclk(aclk), .aresetn(!rst),
        .s_axi_awaddr(s_axi_awaddr), .s_axi_awprot(s_axi_awprot),
        .s_axi_awvalid(s_axi_awvalid), .s_axi_awready(s_axi_awready),
        .s_axi_wdata(s_axi_wdata), .s_axi_wstrb(s_axi_wstrb),
        .s_axi_wvalid(s_axi_wvalid), .s_axi_wready(s_axi_wready),
        .s_axi_bresp(s_axi_bresp), .s_axi_bvalid(s_axi_bvalid), .s_axi_bready(s_axi_bready),
        .s_axi_araddr(s_axi_araddr), .s_axi_arprot(s_axi_arprot),
        .s_axi_arvalid(s_axi_arvalid), .s_axi_arready(s_axi_arready),
        .s_axi_rdata(s_axi_rdata), .s_axi_rresp(s_axi_rresp),
        .s_axi_rvalid(s_axi_rvalid), .s_axi_rready(s_axi_rready),
        .drive_enable(drive_enable), .watchdog_enable(watchdog_enable),
        .fault_clear(fault_clear), .phase_command(phase_command),
        .drive_frequency(drive_frequency), .watchdog_timeout(watchdog_timeout),
        .watchdog_kick(watchdog_kick), .kick(kick),
        .status(status), .encoder_count(count), .index_count(index_count),
        .index_events(index_events), .inputs(switches)
    );

    // ---- watchdog -------------------------------------------------------------
    wire wd_expired;

    usm_watchdog #(.CLK_HZ(CLK_HZ)) u_wd (
        .clk(aclk), .rst(rst), .enable(watchdog_enable), .restart(kick),
        .timeout_us(watchdog_timeout), .expired(wd_expired)
    );

    // ---- fault latches --------------------------------------------------------
    // A fault condition sets its bit on the next edge and, on that same edge,
    // turns the outputs off (run is low while a condition is present). Set
    // wins over FAULT_CLEAR: a condition still present re-latches at once.
    reg  encoder_fault, watchdog_tripped, drive_fault;
    wire set_encoder = enc_illegal;
    wire set_watchdog = wd_expired;
    wire set_drive = drive_fault_f | estop_f;
    wire latched = encoder_fault | watchdog_tripped | drive_fault;
    wire setting = set_encoder | set_watchdog | set_drive;

    always @(posedge aclk) begin
        if (rst) begin
            encoder_fault <= 1'b0;
            watchdog_tripped <= 1'b0;
            drive_fault <= 1'b0;
            drive_active <= 1'b0;
        end else begin
            encoder_fault <= set_encoder | (encoder_fault & !fault_clear);
            watchdog_tripped <= set_watchdog | (watchdog_tripped & !fault_clear);
            drive_fault <= set_drive | (drive_fault & !fault_clear);
            drive_active <= run;
        end
    end

    wire active = drive_enable & !latched;
    wire run = active & !setting;

    assign status = {drive_fault, watchdog_tripped, encoder_fault, active};

    // ---- drive generator ------------------------------------------------------
    usm_drive #(
        .CLK_HZ(CLK_HZ), .F_MIN_HZ(F_MIN_HZ), .F_MAX_HZ(F_MAX_HZ),
        .DEAD_CLKS(DEAD_CLKS), .FREQ_RESET_HZ(51500)
    ) u_drive (
        .clk(aclk), .rst(rst), .run(run),
        .freq_hz(drive_frequency), .phase_q16(phase_command),
        .pa(phase_a), .pa_n(phase_a_n), .pb(phase_b), .pb_n(phase_b_n)
    );

    wire unused = &{1'b0, watchdog_kick};
endmodule
`default_nettype wire
