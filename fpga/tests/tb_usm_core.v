// Test wrapper for cocotb: the clock (CLK_HZ, generated here so that no
// Python runs per clock) and usm_core with every port on a wrapper signal.
`timescale 1ns / 1ps
`default_nettype none
module tb_usm_core #(
    parameter CLK_HZ = 100000000,
    parameter ENC_FILTER_CLKS = 8,
    parameter SWITCH_DEBOUNCE_CLKS = 1,
    parameter FAULT_FILTER_CLKS = 4,
    parameter DEAD_CLKS = 0,
    parameter F_MIN_HZ = 1000,
    parameter F_MAX_HZ = 200000
) (
    output reg         aclk,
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
    output wire        drive_active
);
    localparam real HALF_NS = 500000000.0 / CLK_HZ;

    initial aclk = 1'b0;
    always #(HALF_NS) aclk = ~aclk;

    usm_core #(
        .CLK_HZ(CLK_HZ), .ENC_FILTER_CLKS(ENC_FILTER_CLKS),
        .SWITCH_DEBOUNCE_CLKS(SWITCH_DEBOUNCE_CLKS), .FAULT_FILTER_CLKS(FAULT_FILTER_CLKS),
        .DEAD_CLKS(DEAD_CLKS), .F_MIN_HZ(F_MIN_HZ), .F_MAX_HZ(F_MAX_HZ)
    ) u_core (
        .aclk(aclk), .aresetn(aresetn),
        .s_axi_awaddr(s_axi_awaddr), .s_axi_awprot(s_axi_awprot),
        .s_axi_awvalid(s_axi_awvalid), .s_axi_awready(s_axi_awready),
        .s_axi_wdata(s_axi_wdata), .s_axi_wstrb(s_axi_wstrb),
        .s_axi_wvalid(s_axi_wvalid), .s_axi_wready(s_axi_wready),
        .s_axi_bresp(s_axi_bresp), .s_axi_bvalid(s_axi_bvalid), .s_axi_bready(s_axi_bready),
        .s_axi_araddr(s_axi_araddr), .s_axi_arprot(s_axi_arprot),
        .s_axi_arvalid(s_axi_arvalid), .s_axi_arready(s_axi_arready),
        .s_axi_rdata(s_axi_rdata), .s_axi_rresp(s_axi_rresp),
        .s_axi_rvalid(s_axi_rvalid), .s_axi_rready(s_axi_rready),
        .enc_a(enc_a), .enc_b(enc_b), .enc_z(enc_z),
        .limit_neg(limit_neg), .limit_pos(limit_pos), .home_sw(home_sw),
        .drive_fault_n(drive_fault_n), .estop_n(estop_n),
        .phase_a(phase_a), .phase_a_n(phase_a_n), .phase_b(phase_b), .phase_b_n(phase_b_n),
        .drive_active(drive_active)
    );
endmodule
`default_nettype wire
