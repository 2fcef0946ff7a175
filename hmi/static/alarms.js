"use strict";
// The alarm line under the navigation bar, the overview's top alarms, and the alarm view.
// Priority by shape and number as well as colour: 1 fault (red triangle), 2 warning (yellow
// diamond), 3 information (blue circle); an unacknowledged fault blinks. Every alarm jumps to
// the screen that shows what raised it.
const PRIORITY = { fault: 1, warning: 2, info: 3 };

function alarmText(a) {
  const text = state.lang === "en" ? a.text_en || a.text : a.text;
  const detail = a.detail && a.detail.tc ? tripText(a.detail) : "";
  return detail ? `${text}: ${detail}` : text;
}

function shape(cls) {
  const p = PRIORITY[cls] || 3, s = el("span", "shape p" + p, String(p));
  s.title = t("class." + cls);
  return s;
}

function alarmScreen(a) {
  return state.panel.alarm_screens[a.alarm] || "root";
}

function renderBanner(standing) {
  const banner = document.getElementById("banner"), text = document.getElementById("banner-text");
  const more = document.getElementById("banner-more");
  if (!standing.length) {
    banner.className = "none"; text.textContent = t("alarm.none"); more.textContent = "";
    banner.querySelector(".shape").replaceWith(el("span", "shape"));
    return;
  }
  const top = standing[0];
  const blink = standing.some((a) => a.alarm_class === "fault" && a.unacknowledged);
  banner.className = top.alarm_class + (blink ? " blink" : "") + (top.active ? "" : " gone");
  banner.dataset.alarm = top.alarm;
  banner.querySelector(".shape").replaceWith(shape(top.alarm_class));
  text.textContent = `${t("class." + top.alarm_class)}: ${alarmText(top)}`;
  more.textContent = standing.length > 1 ? t("alarm.more", { n: standing.length - 1 }) : "";
}

function renderTopAlarms(standing) {
  // the overview: the three most severe standing alarms, each a jump to its screen
  const box = document.getElementById("ov-alarms");
  box.replaceChildren();
  for (const a of standing.slice(0, 3)) {
    const b = el("button", "alarm-jump " + a.alarm_class); b.type = "button"; b.dataset.alarm = a.alarm;
    b.append(shape(a.alarm_class), el("span", "text", alarmText(a)));
    b.addEventListener("click", () => { location.hash = alarmScreen(a); });
    box.append(b);
  }
  if (!standing.length) box.append(el("span", "hint", t("alarm.none")));
}

function currentAlarmView() {
  const tab = document.querySelector(".alarm-tools .tab.current");
  return tab ? tab.dataset.view : "standing";
}

function shortClock(t_ns) {
  // the time of day, and the date too when it is not today
  if (!t_ns) return "–";
  const d = new Date(t_ns / 1e6), full = formatClock(t_ns, state.lang);
  return d.toDateString() === new Date().toDateString() ? full.split(" ").pop() : full;
}

function renderAlarmTable() {
  const table = document.getElementById("alarm-table"), view = currentAlarmView();
  const head = el("tr"), body = table.tBodies[0];
  body.replaceChildren();
  if (view === "standing") {
    for (const k of ["alarm.class", "alarm.text", "alarm.came", "alarm.went", "alarm.acked", "", ""]) head.append(el("th", "", k ? t(k) : ""));
    for (const a of state.alarms.standing) {
      const tr = el("tr", a.alarm_class + (a.unacknowledged ? " unacked" : "") + (a.active ? "" : " gone"));
      tr.dataset.alarm = a.alarm;
      const ack = el("td");
      if (a.unacknowledged) {
        const b = el("button", "ack", t("alarm.ack")); b.type = "button"; b.disabled = !state.canWrite;
        b.addEventListener("click", () => acknowledge(a.alarm));
        ack.append(b);
      } else if (a.needs_ack) ack.append(t("alarm.acked_short"));
      const go = el("td"), jump = el("button", "jump", t("alarm.jump")); jump.type = "button";
      jump.addEventListener("click", () => { location.hash = alarmScreen(a); });
      go.append(jump);
      const cls = el("td", "class"); cls.append(shape(a.alarm_class), t("class." + a.alarm_class));
      tr.append(cls, el("td", "text", alarmText(a)),
        el("td", "", shortClock(a.came_ns)), el("td", "went", a.went_ns ? shortClock(a.went_ns) : t("alarm.still")),
        el("td", "acked", a.acked_ns ? `${a.acked_by} ${shortClock(a.acked_ns)}` : a.needs_ack ? "–" : t("alarm.no_ack")), ack, go);
      body.append(tr);
    }
    if (!state.alarms.standing.length) {
      const tr = el("tr", "empty"); const td = el("td", "", t("alarm.none")); td.colSpan = 7; tr.append(td); body.append(tr);
    }
  } else {
    for (const k of ["alarm.time", "alarm.class", "alarm.text", "alarm.event"]) head.append(el("th", "", t(k)));
    for (const rec of state.alarms.history.slice().reverse()) {
      const tr = el("tr", rec.class || "");
      const what = rec.event === "acknowledged" ? t("alarm.ev_ack", { user: rec.user || "?" }) : t("alarm.ev_" + rec.event);
      const cls = el("td", "class");
      if (rec.class) cls.append(shape(rec.class), t("class." + rec.class));
      tr.append(el("td", "", shortClock(rec.t_ns)), cls, el("td", "text", alarmText(rec)), el("td", "", what));
      body.append(tr);
    }
  }
  table.tHead.replaceChildren(head);
}
