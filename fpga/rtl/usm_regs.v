// usm_regs: AXI4-Lite slave (32-bit data, 12-bit byte address: one 4 KiB
// page) and the register file of docs/fpga-registers.md, map 1.1.
//
// - One outstanding write and one outstanding read; AW and W are accepted
//   independently, in any order. The write takes effect on the clock edge
//   after both have been accepted; B follows on that same edge.
//   A read returns the register as it was one clock after the AR handshake
//   (the address is registered first; R valid two clocks after AR).
// - Only full-word writes (WSTRB = 4'hF) are performed; a partial write is
//   ignored and answered SLVERR (the map allows aligned 32-bit accesses only).
//   Address bits [1:0] are ignored. Everything else answers OKAY.
// - RO registers and the reserved space ignore writes; the reserved space
//   and undefined bits read 0.
// - CONTROL.FAULT_CLEAR is never stored: writing 1 pulses fault_clear for
//   one clock and the bit reads 0 ("the core clears the bit").
// - WATCHDOG_KICK: writing a value different from the one held pulses
//   `kick` (the watchdog restarts); the register holds what was written.
// AWPROT/ARPROT are accepted and ignored.
`default_nettype none
module usm_regs #(
    parameter [31:0] ID_VALUE = 32'h314D5355,      // "USM1" little-endian
    parameter [31:0] VERSION_VALUE = 32'h00010001, // 1.1
    parameter [31:0] FREQ_RESET = 32'd51500,
    parameter [31:0] TIMEOUT_RESET = 32'd10000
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
    output reg  [1:0]  s_axi_bresp,
    output reg         s_axi_bvalid,
    input  wire        s_axi_bready,
    input  wire [11:0] s_axi_araddr,
    input  wire [2:0]  s_axi_arprot,
    input  wire        s_axi_arvalid,
    output wire        s_axi_arready,
    output reg  [31:0] s_axi_rdata,
    output wire [1:0]  s_axi_rresp,
    output reg         s_axi_rvalid,
    input  wire        s_axi_rready,

    output reg         drive_enable,
    output reg         watchdog_enable,
    output reg         fault_clear,
    output reg  [31:0] phase_command,
    output reg  [31:0] drive_frequency,
    output reg  [31:0] watchdog_timeout,
    output reg  [31:0] watchdog_kick,
    output reg         kick,

    input  wire [3:0]  status,
    input  wire [31:0] encoder_count,
    input  wire [31:0] index_count,
    input  wire [31:0] index_events,
    input  wire [2:0]  inputs
);
    localparam [9:0] A_ID = 10'h000, A_VERSION = 10'h001, A_CONTROL = 10'h002,
                     A_STATUS = 10'h003, A_ENCODER_COUNT = 10'h004,
                     A_PHASE_COMMAND = 10'h005, A_DRIVE_FREQUENCY_HZ = 10'h006,
                     A_WATCHDOG_TIMEOUT_US = 10'h007, A_WATCHDOG_KICK = 10'h008,
                     A_INDEX_COUNT = 10'h009, A_INDEX_EVENTS = 10'h00A,
                     A_INPUTS = 10'h00B;
    localparam [1:0] OKAY = 2'b00, SLVERR = 2'b10;

    wire rst = !aresetn;

    // ---- write channel ----------------------------------------------------
    // The address is decoded and WSTRB checked as they are accepted, so the
    // write itself is a short path to the register enables.
    localparam S_CONTROL = 0, S_PHASE = 1, S_FREQ = 2, S_TIMEOUT = 3, S_KICK = 4;

    reg        aw_full, w_full;
    reg [4:0]  aw_sel;      // one-hot: the writable register addressed, if any
    reg [31:0] w_data;
    reg        full_word;   // WSTRB = 4'hF

    assign s_axi_awready = !aw_full && !rst;
    assign s_axi_wready = !w_full && !rst;

    wire do_write = aw_full && w_full && !s_axi_bvalid;
    wire wr = do_write && full_word;
    wire [9:0] aw_word_in = s_axi_awaddr[11:2];

    always @(posedge aclk) begin
        if (rst) begin
            aw_full <= 1'b0;
            w_full <= 1'b0;
            aw_sel <= 5'd0;
            w_data <= 32'd0;
            full_word <= 1'b0;
            s_axi_bvalid <= 1'b0;
            s_axi_bresp <= OKAY;
        end else begin
            if (s_axi_awvalid && s_axi_awready) begin
                aw_full <= 1'b1;
                aw_sel <= {aw_word_in == A_WATCHDOG_KICK, aw_word_in == A_WATCHDOG_TIMEOUT_US,
                           aw_word_in == A_DRIVE_FREQUENCY_HZ, aw_word_in == A_PHASE_COMMAND,
                           aw_word_in == A_CONTROL};
            end
            if (s_axi_wvalid && s_axi_wready) begin
                w_full <= 1'b1;
                w_data <= s_axi_wdata;
                full_word <= (s_axi_wstrb == 4'hF);
            end
            if (do_write) begin
                aw_full <= 1'b0;
                w_full <= 1'b0;
                s_axi_bvalid <= 1'b1;
                s_axi_bresp <= full_word ? OKAY : SLVERR;
            end else if (s_axi_bvalid && s_axi_bready) begin
                s_axi_bvalid <= 1'b0;
            end
        end
    end

    // ---- registers ----------------------------------------------------------
    always @(posedge aclk) begin
        if (rst) begin
            drive_enable <= 1'b0;
            watchdog_enable <= 1'b0;
            fault_clear <= 1'b0;
            phase_command <= 32'd0;
            drive_frequency <= FREQ_RESET;
            watchdog_timeout <= TIMEOUT_RESET;
            watchdog_kick <= 32'd0;
            kick <= 1'b0;
        end else begin
            fault_clear <= 1'b0;
            kick <= 1'b0;
            // RO registers and the reserved space select nothing: ignored.
            if (wr && aw_sel[S_CONTROL]) begin
                drive_enable <= w_data[0];
                watchdog_enable <= w_data[1];
                fault_clear <= w_data[2];
            end
            if (wr && aw_sel[S_PHASE])
                phase_command <= w_data;
            if (wr && aw_sel[S_FREQ])
                drive_frequency <= w_data;
            if (wr && aw_sel[S_TIMEOUT])
                watchdog_timeout <= w_data;
            if (wr && aw_sel[S_KICK]) begin
                watchdog_kick <= w_data;
                kick <= (w_data != watchdog_kick);
            end
        end
    end

    // ---- read channel -------------------------------------------------------
    reg [31:0] rmux;

    reg       ar_full;
    reg [9:0] ar_word;

    always @(*) begin
        case (ar_word)
            A_ID: rmux = ID_VALUE;
            A_VERSION: rmux = VERSION_VALUE;
            A_CONTROL: rmux = {30'd0, watchdog_enable, drive_enable};
            A_STATUS: rmux = {28'd0, status};
            A_ENCODER_COUNT: rmux = encoder_count;
            A_PHASE_COMMAND: rmux = phase_command;
            A_DRIVE_FREQUENCY_HZ: rmux = drive_frequency;
            A_WATCHDOG_TIMEOUT_US: rmux = watchdog_timeout;
            A_WATCHDOG_KICK: rmux = watchdog_kick;
            A_INDEX_COUNT: rmux = index_count;
            A_INDEX_EVENTS: rmux = index_events;
            A_INPUTS: rmux = {29'd0, inputs};
            default: rmux = 32'd0;
        endcase
    end

    assign s_axi_arready = !ar_full && !s_axi_rvalid && !rst;
    assign s_axi_rresp = OKAY;

    always @(posedge aclk) begin
        if (rst) begin
            ar_full <= 1'b0;
            ar_word <= 10'd0;
            s_axi_rvalid <= 1'b0;
            s_axi_rdata <= 32'd0;
        end else if (s_axi_arvalid && s_axi_arready) begin
            ar_full <= 1'b1;
            ar_word <= s_axi_araddr[11:2];
        end else if (ar_full) begin
            ar_full <= 1'b0;
            s_axi_rvalid <= 1'b1;
            s_axi_rdata <= rmux;
        end else if (s_axi_rvalid && s_axi_rready) begin
            s_axi_rvalid <= 1'b0;
        end
    end

    // Unused inputs (kept for a complete AXI4-Lite port).
    wire unused = &{1'b0, s_axi_awprot, s_axi_arprot, s_axi_awaddr[1:0], s_axi_araddr[1:0]};
endmodule
`default_nettype wire
