// Campaigns and their devices (docs/database.md "Tables"): the campaign row reader and writers.
#include "store_internal.h"

namespace nf::db {

using namespace detail;  // the shared helpers of store_internal.h

// ---- campaigns ----------------------------------------------------------------------------------
namespace {

constexpr const char* kCampaignColumns =
    "SELECT id, name, plan_json, parameters_json, nfbench_version, host, started_utc, created_utc, "
    "status, uut_model, uut_serial, operator_name, uuid, bench_id FROM campaigns";

CampaignRecord readCampaign(SQLite::Statement& st) {
  CampaignRecord c;
  c.id = rowIdAt(st, 0);  // INTEGER PRIMARY KEY: always an integer
  c.name = text(st.getColumn(1));
  c.plan_json = text(st.getColumn(2));
  c.parameters_json = text(st.getColumn(3));
  c.provenance.nfbench_version = text(st.getColumn(4));
  c.provenance.host = text(st.getColumn(5));
  c.provenance.started_utc = text(st.getColumn(6));
  c.created_utc = text(st.getColumn(7));
  c.status = campaignStatusFromString(text(st.getColumn(8)));
  c.provenance.uut_model = text(st.getColumn(9));
  c.provenance.uut_serial = text(st.getColumn(10));
  c.provenance.operator_name = text(st.getColumn(11));
  c.uuid = text(st.getColumn(12));
  c.provenance.bench_id = text(st.getColumn(13));
  return c;
}

// (v8) A multi-unit campaign's units; also part of readDevices' job: the campaign's provenance.
void readUnits(SQLite::Database& db, CampaignRecord& c) {
  SQLite::Statement st(db, "SELECT unit, serial, model FROM campaign_units WHERE campaign_id = ? ORDER BY unit");
  st.bind(1, static_cast<std::int64_t>(c.id));
  while (st.executeStep()) {
    c.units.push_back({st.getColumn(0).getInt(), text(st.getColumn(1)), text(st.getColumn(2))});
  }
}

void readDevices(SQLite::Database& db, CampaignRecord& c) {
  SQLite::Statement st(db, "SELECT role, identity FROM devices WHERE campaign_id = ? ORDER BY id");
  st.bind(1, static_cast<std::int64_t>(c.id));
  while (st.executeStep()) c.provenance.devices.push_back({text(st.getColumn(0)), text(st.getColumn(1))});
  readUnits(db, c);
}

void insertDevice(SQLite::Database& db, RowId campaign_id, const DeviceIdentity& d) {
  SQLite::Statement st(db, "INSERT INTO devices (campaign_id, role, identity) VALUES (?, ?, ?)");
  st.bind(1, static_cast<std::int64_t>(campaign_id));
  st.bind(2, d.role);
  st.bind(3, d.identity);
  st.exec();
}

}  // namespace

RowId Store::createCampaign(const NewCampaign& c) {
  impl_->requireWritable("create a campaign");
  requireJson(c.plan_json, "plan_json", false);
  requireJson(c.parameters_json, "parameters_json", false);
  return impl_->guarded("create campaign", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(impl_->db,
                         "INSERT INTO campaigns (name, plan_json, parameters_json, nfbench_version, host, "
                         "started_utc, created_utc, status, uut_model, uut_serial, operator_name, uuid, bench_id) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?, 'planned', ?, ?, ?, ?, ?)");
    const std::string now = nowUtc();
    st.bind(1, c.name);
    st.bind(2, c.plan_json);
    st.bind(3, c.parameters_json);
    st.bind(4, c.provenance.nfbench_version);
    st.bind(5, c.provenance.host);
    st.bind(6, c.provenance.started_utc.empty() ? now : c.provenance.started_utc);
    st.bind(7, now);
    st.bind(8, c.provenance.uut_model);
    st.bind(9, c.provenance.uut_serial);
    st.bind(10, c.provenance.operator_name);
    st.bind(11, newUuid());
    st.bind(12, c.provenance.bench_id.empty() ? hostName() : c.provenance.bench_id);
    st.exec();
    const RowId id = impl_->db.getLastInsertRowid();
    for (const auto& d : c.provenance.devices) insertDevice(impl_->db, id, d);
    SQLite::Statement unit(impl_->db,
                           "INSERT INTO campaign_units (campaign_id, unit, serial, model) VALUES (?, ?, ?, ?)");
    for (const CampaignUnit& u : c.units) {
      unit.bind(1, static_cast<std::int64_t>(id));
      unit.bind(2, u.unit);
      unit.bind(3, u.serial);
      unit.bind(4, u.model);
      unit.exec();
      unit.reset();
    }
    tx.commit();
    return id;
  });
}

void Store::setCampaignStatus(RowId id, CampaignStatus status) {
  impl_->requireWritable("set a campaign status");
  impl_->guarded("set campaign status", [&] {
    SQLite::Statement st(impl_->db, "UPDATE campaigns SET status = ? WHERE id = ?");
    st.bind(1, toString(status));
    st.bind(2, static_cast<std::int64_t>(id));
    if (st.exec() != 1) {
      throw StoreError(StoreErrorKind::kNoSuchRow,
                       "database '" + impl_->path + "': no campaign with id " + std::to_string(id));
    }
  });
}

std::optional<CampaignRecord> Store::campaign(RowId id) const {
  return impl_->guarded("read campaign", [&]() -> std::optional<CampaignRecord> {
    SQLite::Statement st(impl_->db, std::string(kCampaignColumns) + " WHERE id = ?");
    st.bind(1, static_cast<std::int64_t>(id));
    if (!st.executeStep()) return std::nullopt;
    CampaignRecord c = readCampaign(st);
    readDevices(impl_->db, c);
    return c;
  });
}

std::vector<CampaignRecord> Store::campaigns() const {
  return impl_->guarded("list campaigns", [&] {
    std::vector<CampaignRecord> out;
    SQLite::Statement st(impl_->db, std::string(kCampaignColumns) + " ORDER BY id");
    while (st.executeStep()) out.push_back(readCampaign(st));
    for (auto& c : out) readDevices(impl_->db, c);
    return out;
  });
}

std::optional<RowId> Store::latestCampaignId() const {
  return impl_->guarded("find latest campaign", [&]() -> std::optional<RowId> {
    SQLite::Statement st(impl_->db, "SELECT max(id) FROM campaigns");
    st.executeStep();
    return optId(st.getColumn(0));
  });
}

void Store::addDevice(RowId campaign_id, const DeviceIdentity& device) {
  impl_->requireWritable("add a device");
  impl_->guarded("add device", [&] {
    impl_->requireCampaign(campaign_id);
    insertDevice(impl_->db, campaign_id, device);
  });
}

}  // namespace nf::db
