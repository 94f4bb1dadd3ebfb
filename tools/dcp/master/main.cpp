// evtms_dcp_master: a small DCP 1.0 master on DCPLib's master API, the test harness of
// `evtms dcp serve` (tools/dcp/check.sh). It reads the slave description with DCPLib's
// reader, registers the slave, configures one input data id (every input the table names)
// and one output data id (every output), and then
//   --mode check : only reads the slave description (DCPLib's schema validation) and exits;
//   --mode nrt   : initialises, runs non-real time with STC_do_step over --duration-s seconds
//                  in communication steps of --comm-step-s, the inputs interpolated linearly in
//                  the table at each communication point and held over the step; writes every
//                  output at every communication point to --out (CSV);
//   --mode srt   : runs soft real time for --duration-s seconds at the time resolution
//                  --res-ms, sending the inputs every period; reports PDUs received and lost.
// Exit code 0: the run went through every state to ALIVE; 1: a NACK, a timeout or a reader error.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

// DCPLib's headers use the standard library without including it: after it
#include <dcp/driver/ethernet/udp/UdpDriver.hpp>
#include <dcp/helper/Helper.hpp>
#include <dcp/logic/DcpManagerMaster.hpp>
#include <dcp/xml/DcpSlaveDescriptionReader.hpp>

namespace {

struct Table {
    std::vector<std::string> names;
    std::vector<double> time;
    std::vector<std::vector<double>> rows;  // rows[i][column]

    // linear interpolation of column c at time t, held outside the table
    double at(size_t c, double t) const {
        if (time.empty()) return 0.0;
        if (t <= time.front()) return rows.front()[c];
        if (t >= time.back()) return rows.back()[c];
        size_t lo = 0, hi = time.size() - 1;
        while (hi - lo > 1) {
            size_t mid = (lo + hi) / 2;
            if (time[mid] <= t) lo = mid; else hi = mid;
        }
        double w = (t - time[lo]) / (time[hi] - time[lo]);
        return rows[lo][c] + w * (rows[hi][c] - rows[lo][c]);
    }
};

bool read_table(const std::string &path, Table &tab, std::string &err) {
    std::ifstream f(path);
    if (!f) { err = path + ": cannot read"; return false; }
    std::string line;
    bool header = false;
    size_t lineno = 0;
    while (std::getline(f, line)) {
        ++lineno;
        if (line.empty() || line[0] == '#') continue;
        std::stringstream ss(line);
        std::string cell;
        std::vector<std::string> cells;
        while (std::getline(ss, cell, ',')) cells.push_back(cell);
        if (!header) { tab.names = cells; header = true; continue; }
        if (cells.size() != tab.names.size()) { err = path + ":" + std::to_string(lineno) + ": wrong number of values"; return false; }
        std::vector<double> row;
        for (auto &c : cells) {
            char *end = nullptr;
            double v = std::strtod(c.c_str(), &end);
            if (end == c.c_str()) { err = path + ":" + std::to_string(lineno) + ": not a number: " + c; return false; }
            row.push_back(v);
        }
        tab.time.push_back(row[0]);
        tab.rows.push_back(row);
    }
    if (tab.names.empty() || tab.names[0] != "time_s" || tab.rows.size() < 2) { err = path + ": expected a header time_s,… and two rows or more"; return false; }
    return true;
}

struct Args {
    std::string mode = "nrt", dcpx, inputs, out, host = "127.0.0.1";
    uint16_t port = 0;
    double duration_s = 600.0, comm_step_s = 0.1, res_ms = 1.0, timeout_s = 60.0;
};

bool parse(int argc, char **argv, Args &a) {
    for (int i = 1; i < argc; ++i) {
        std::string k = argv[i];
        if (i + 1 >= argc) { std::cerr << "evtms_dcp_master: " << k << " needs a value\n"; return false; }
        std::string v = argv[++i];
        if (k == "--mode") a.mode = v;
        else if (k == "--dcpx") a.dcpx = v;
        else if (k == "--inputs") a.inputs = v;
        else if (k == "--out") a.out = v;
        else if (k == "--master-host") a.host = v;
        else if (k == "--master-port") a.port = (uint16_t) std::stoi(v);
        else if (k == "--duration-s") a.duration_s = std::stod(v);
        else if (k == "--comm-step-s") a.comm_step_s = std::stod(v);
        else if (k == "--res-ms") a.res_ms = std::stod(v);
        else if (k == "--timeout-s") a.timeout_s = std::stod(v);
        else { std::cerr << "evtms_dcp_master: unknown argument " << k << "\n"; return false; }
    }
    if (a.dcpx.empty()) { std::cerr << "evtms_dcp_master: give --dcpx FILE\n"; return false; }
    if (a.mode != "check" && a.port == 0) { std::cerr << "evtms_dcp_master: give --master-port PORT\n"; return false; }
    return true;
}

const uint16_t DATA_IN = 1, DATA_OUT = 2;
const uint8_t SLAVE = 1;

class Master {
public:
    Master(const Args &a, std::shared_ptr<SlaveDescription_t> sd, const Table &tab)
        : a(a), sd(sd), tab(tab), driver(a.host, a.port) {
        manager = new DcpManagerMaster(driver.getDcpDriver());
        slave_host = *sd->TransportProtocols.UDP_IPv4->Control->host;
        slave_port = *sd->TransportProtocols.UDP_IPv4->Control->port;
        slave_ip = asio::ip::address_v4::from_string(slave_host).to_ulong();
        master_ip = asio::ip::address_v4::from_string(a.host).to_ulong();
        uint8_t net[6];
        std::memcpy(net, &slave_port, 2);
        std::memcpy(net + 2, &slave_ip, 4);
        driver.getDcpDriver().setSlaveNetworkInformation(SLAVE, net);
        // the master's inputs go to the slave's control port
        driver.getDcpDriver().setTargetNetworkInformation(DATA_IN, net);
        for (auto &v : sd->Variables) {
            if (v.Input) {
                for (size_t c = 1; c < tab.names.size(); ++c)
                    if (tab.names[c] == v.name) { in_vr.push_back(v.valueReference); in_col.push_back(c); }
            } else if (v.Output) {
                out_vr.push_back(v.valueReference);
                out_name.push_back(v.name);
            }
        }
        res_num = 1;
        res_den = a.mode == "srt" ? (uint32_t) (1000.0 / a.res_ms + 0.5) : 1000;
        steps = a.mode == "srt" ? 1 : (uint32_t) (a.comm_step_s * res_den + 0.5);
        n_steps = (uint64_t) (a.duration_s / (a.mode == "srt" ? a.res_ms * 1e-3 : a.comm_step_s) + 0.5);
        manager->setAckReceivedListener<SYNC>([this](uint8_t, uint16_t) { onAck(); });
        manager->setNAckReceivedListener<SYNC>([this](uint8_t, uint16_t seq, DcpError e) {
            fail("RSP_nack for sequence id " + std::to_string(seq) + ": " + to_string(e));
        });
        manager->setStateChangedNotificationReceivedListener<SYNC>([this](uint8_t, DcpState s) { onState(s); });
        manager->setDataReceivedListener<SYNC>([this](uint16_t id, size_t len, uint8_t *p) { onData(id, len, p); });
        manager->setInputOutputPduMissedListener<SYNC>([this](uint16_t) { missed_out++; });
        manager->setPduMissedListener<SYNC>([this](uint8_t) { fail("a response PDU was missed"); });
    }

    ~Master() { delete manager; }

    int run() {
        if (in_vr.empty() && a.mode == "nrt") { std::cerr << "evtms_dcp_master: the table names none of the slave's inputs\n"; return 1; }
        if (!a.out.empty()) {
            csv.open(a.out);
            if (!csv) { std::cerr << "evtms_dcp_master: " << a.out << ": cannot write\n"; return 1; }
            csv << "time_s";
            for (auto &n : out_name) csv << "," << n;
            csv << "\n";
            csv.precision(17);
        }
        std::thread io(&DcpManagerMaster::start, manager);
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        t_begin = std::chrono::steady_clock::now();
        manager->STC_register(SLAVE, DcpState::ALIVE, convertToUUID(sd->uuid),
                              a.mode == "srt" ? DcpOpMode::SRT : DcpOpMode::NRT, 1, 0);
        {
            std::unique_lock<std::mutex> l(m);
            bool ok = cv.wait_for(l, std::chrono::duration<double>(a.timeout_s), [this] { return done; });
            if (!ok) error = "timed out after " + std::to_string(a.timeout_s) + " s in state " + to_string(last_state);
        }
        manager->stop();
        io.join();
        if (srt_thread.joinable()) srt_thread.join();
        double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
        std::printf("{\"mode\": \"%s\", \"ok\": %s, \"error\": \"%s\", \"inputs\": %zu, \"outputs\": %zu, "
                    "\"steps\": %llu, \"data_received\": %llu, \"data_sent\": %llu, \"data_missed_by_master\": %llu, "
                    "\"wall_s\": %.3f}\n",
                    a.mode.c_str(), error.empty() ? "true" : "false", error.c_str(), in_vr.size(), out_vr.size(),
                    (unsigned long long) k, (unsigned long long) received, (unsigned long long) sent,
                    (unsigned long long) missed_out.load(), wall);
        return error.empty() ? 0 : 1;
    }

private:
    void fail(const std::string &why) {
        std::lock_guard<std::mutex> l(m);
        if (error.empty()) error = why;
        done = true;
        cv.notify_all();
    }

    void finish() {
        std::lock_guard<std::mutex> l(m);
        done = true;
        cv.notify_all();
    }

    void sendInputs(double t) {
        std::vector<uint8_t> payload(in_vr.size() * 8);
        for (size_t i = 0; i < in_vr.size(); ++i) {
            double v = tab.at(in_col[i], t);
            std::memcpy(payload.data() + 8 * i, &v, 8);
        }
        manager->DAT_input_output(DATA_IN, payload.data(), payload.size());
        sent++;
    }

    void configure() {
        acks_expected = 0;
        acks = 0;
        manager->CFG_time_res(SLAVE, res_num, res_den); acks_expected++;
        manager->CFG_scope(SLAVE, DATA_IN, DcpScope::Initialization_Run_NonRealTime); acks_expected++;
        manager->CFG_scope(SLAVE, DATA_OUT, DcpScope::Initialization_Run_NonRealTime); acks_expected++;
        for (size_t i = 0; i < in_vr.size(); ++i) {
            manager->CFG_input(SLAVE, DATA_IN, (uint16_t) i, in_vr[i], DcpDataType::float64); acks_expected++;
        }
        for (size_t i = 0; i < out_vr.size(); ++i) {
            manager->CFG_output(SLAVE, DATA_OUT, (uint16_t) i, out_vr[i]); acks_expected++;
        }
        manager->CFG_steps(SLAVE, DATA_OUT, 1); acks_expected++;
        manager->CFG_source_network_information_UDP(SLAVE, DATA_IN, slave_ip, slave_port); acks_expected++;
        manager->CFG_target_network_information_UDP(SLAVE, DATA_OUT, master_ip, a.port); acks_expected++;
        manager->CFG_logging(SLAVE, 1, DcpLogLevel::LVL_WARNING, DcpLogMode::LOG_ON_REQUEST); acks_expected++;
        configuring = true;
    }

    void onAck() {
        if (!configuring) return;
        if (++acks == acks_expected) {
            configuring = false;
            manager->STC_prepare(SLAVE, DcpState::CONFIGURATION);
        }
    }

    void onData(uint16_t id, size_t len, uint8_t *p) {
        if (id != DATA_OUT || len != out_vr.size() * 8) return;
        received++;
        if (!csv.is_open()) return;
        csv << t_out;
        for (size_t i = 0; i < out_vr.size(); ++i) {
            double v;
            std::memcpy(&v, p + 8 * i, 8);
            csv << "," << v;
        }
        csv << "\n";
    }

    void srtInputs() {
        // the inputs every period, paced by the clock, until the run's end
        auto period = std::chrono::duration<double>(a.res_ms * 1e-3);
        auto t0 = std::chrono::steady_clock::now();
        uint64_t j = 0;
        while (!stop_inputs) {
            double t = j * a.res_ms * 1e-3;
            sendInputs(t);
            ++j;
            auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period * (double) j);
            std::this_thread::sleep_until(due);
            if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(a.duration_s)) break;
        }
        k = j;
        manager->STC_stop(SLAVE, DcpState::RUNNING);
    }

    void onState(DcpState s) {
        last_state = s;
        switch (s) {
            case DcpState::CONFIGURATION: configure(); break;
            case DcpState::PREPARED: manager->STC_configure(SLAVE, DcpState::PREPARED); break;
            case DcpState::CONFIGURED:
                if (!initialized) {
                    initialized = true;
                    sendInputs(0.0);
                    manager->STC_initialize(SLAVE, DcpState::CONFIGURED);
                } else {
                    // NRT: start time irrelevant; SRT: now (0)
                    manager->STC_run(SLAVE, DcpState::CONFIGURED, 0);
                }
                break;
            case DcpState::INITIALIZED:
                t_out = 0.0;
                manager->STC_send_outputs(SLAVE, DcpState::INITIALIZED);
                break;
            case DcpState::SYNCHRONIZED:
                if (a.mode == "srt") srt_thread = std::thread(&Master::srtInputs, this);
                manager->STC_run(SLAVE, DcpState::SYNCHRONIZED, 0);
                break;
            case DcpState::RUNNING:
                if (a.mode == "srt") break;
                if (k < n_steps) {
                    sendInputs(k * a.comm_step_s);
                    manager->STC_do_step(SLAVE, DcpState::RUNNING, steps);
                    ++k;
                    t_out = k * a.comm_step_s;
                } else {
                    manager->STC_stop(SLAVE, DcpState::RUNNING);
                }
                break;
            case DcpState::COMPUTED: manager->STC_send_outputs(SLAVE, DcpState::COMPUTED); break;
            case DcpState::STOPPED: stop_inputs = true; manager->STC_deregister(SLAVE, DcpState::STOPPED); break;
            case DcpState::ERROR_HANDLING: case DcpState::ERROR_RESOLVED:
                fail(std::string("the slave went to ") + to_string(s)); break;
            case DcpState::ALIVE: finish(); break;
            default: break;
        }
    }

    const Args &a;
    std::shared_ptr<SlaveDescription_t> sd;
    const Table &tab;
    UdpDriver driver;
    DcpManagerMaster *manager;
    std::string slave_host;
    uint16_t slave_port;
    uint32_t slave_ip, master_ip;
    std::vector<uint64_t> in_vr, out_vr;
    std::vector<size_t> in_col;
    std::vector<std::string> out_name;
    uint32_t res_num, res_den, steps;
    uint64_t n_steps, k = 0, received = 0, sent = 0;
    std::atomic<uint64_t> missed_out{0};
    std::atomic<bool> stop_inputs{false};
    double t_out = 0.0;
    bool initialized = false, configuring = false;
    size_t acks = 0, acks_expected = 0;
    std::ofstream csv;
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    std::string error;
    DcpState last_state = DcpState::ALIVE;
    std::thread srt_thread;
    std::chrono::steady_clock::time_point t_begin;
};

}  // namespace

int main(int argc, char **argv) {
    Args a;
    if (!parse(argc, argv, a)) return 2;
    std::shared_ptr<SlaveDescription_t> sd;
    try {
        sd = readSlaveDescription(a.dcpx.c_str());
    } catch (const std::exception &e) {
        std::cerr << "evtms_dcp_master: " << a.dcpx << ": DCPLib's reader refused it: " << e.what() << "\n";
        return 1;
    }
    if (!sd) { std::cerr << "evtms_dcp_master: " << a.dcpx << ": DCPLib's reader could not read it\n"; return 1; }
    size_t n_in = 0, n_out = 0, n_par = 0;
    for (auto &v : sd->Variables) { n_in += !!v.Input; n_out += !!v.Output; n_par += !!v.Parameter; }
    if (a.mode == "check") {
        bool udp = sd->TransportProtocols.UDP_IPv4 != nullptr;
        std::printf("{\"slave\": \"%s\", \"uuid\": \"%s\", \"variables\": %zu, \"inputs\": %zu, \"outputs\": %zu, "
                    "\"parameters\": %zu, \"srt\": %s, \"nrt\": %s, \"udp\": %s}\n",
                    sd->dcpSlaveName.c_str(), sd->uuid.c_str(), sd->Variables.size(), n_in, n_out, n_par,
                    sd->OpMode.SoftRealTime ? "true" : "false", sd->OpMode.NonRealTime ? "true" : "false",
                    udp ? "true" : "false");
        return udp ? 0 : 1;
    }
    Table tab;
    if (!a.inputs.empty()) {
        std::string err;
        if (!read_table(a.inputs, tab, err)) { std::cerr << "evtms_dcp_master: " << err << "\n"; return 2; }
    } else {
        tab.names = {"time_s"};
        tab.time = {0.0, 1.0};
        tab.rows = {{0.0}, {1.0}};
    }
    Master m(a, sd, tab);
    return m.run();
}
