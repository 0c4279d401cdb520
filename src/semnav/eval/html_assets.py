"""The inline style sheet and script of the run page (:mod:`semnav.eval.html`); no framework, no network.

The script makes every ``table.sortable`` sortable by a click on a column header (numbers by value,
text alphabetically; cells may carry their sort key in ``data-v``; the header gets ``aria-sort``), and
filters the rows of ``#episodes`` by the words typed into ``#filter`` (every word must occur in the
row's text, case-insensitive) and by the outcome chosen in ``#outcome``; ``#shown`` counts the rows
left. It never fetches anything.
"""

from __future__ import annotations

STYLE = """
body{font:14px/1.4 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;max-width:1400px;padding:0 1em 3em;color:#222}
h1{margin:.6em 0 .2em}h2{margin-top:1.6em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.5em 0;font-size:13px}
th,td{border:1px solid #ddd;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#f3f3f3}
table.sortable th{cursor:pointer;user-select:none;white-space:nowrap}
table.sortable th[aria-sort=ascending]::after{content:" \\25B2"}
table.sortable th[aria-sort=descending]::after{content:" \\25BC"}
td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.success td.outcome{color:#1a7f37}tr.fail td.outcome{color:#b3261e}tr.error td.outcome{color:#8250df}
.warn{background:#fff4e5;border:1px solid #f0b050;padding:.5em 1em}
.note{color:#555}
.controls{margin:.5em 0}.controls input{width:24em;padding:3px}
.plots{display:flex;flex-wrap:wrap;gap:8px;align-items:flex-start}.plots img{max-width:100%;border:1px solid #eee}
.episode{border:1px solid #ddd;margin:1em 0;padding:.5em 1em}
.episode img{max-width:100%;height:auto}
.episode video{max-width:640px;display:block;margin-top:.5em}
nav a{margin-right:1em}
"""

SCRIPT = r"""
(function(){
  function key(td){var v=td.getAttribute('data-v');return v===null?td.textContent.trim():v;}
  function sortBy(table,col,th){
    var body=table.tBodies[0],rows=Array.prototype.slice.call(body.rows);
    var asc=th.getAttribute('aria-sort')!=='ascending';
    var num=rows.every(function(r){var k=key(r.cells[col]);return k===''||!isNaN(Number(k));});
    rows.sort(function(a,b){
      var x=key(a.cells[col]),y=key(b.cells[col]),c;
      if(num){x=x===''?-Infinity:Number(x);y=y===''?-Infinity:Number(y);c=x<y?-1:x>y?1:0;}
      else{c=x.localeCompare(y);}
      return asc?c:-c;});
    rows.forEach(function(r){body.appendChild(r);});
    Array.prototype.forEach.call(table.tHead.rows[0].cells,function(h){h.removeAttribute('aria-sort');});
    th.setAttribute('aria-sort',asc?'ascending':'descending');
  }
  Array.prototype.forEach.call(document.querySelectorAll('table.sortable'),function(table){
    Array.prototype.forEach.call(table.tHead.rows[0].cells,function(th,i){
      th.addEventListener('click',function(){sortBy(table,i,th);});});});
  var box=document.getElementById('filter'),sel=document.getElementById('outcome');
  var table=document.getElementById('episodes'),shown=document.getElementById('shown');
  function filter(){
    var words=box.value.toLowerCase().split(/\s+/).filter(Boolean),want=sel.value,n=0;
    Array.prototype.forEach.call(table.tBodies[0].rows,function(r){
      var t=r.textContent.toLowerCase();
      var ok=words.every(function(w){return t.indexOf(w)>=0;})&&(!want||r.getAttribute('data-outcome')===want);
      r.hidden=!ok;if(ok)n++;});
    shown.textContent=String(n);
  }
  if(box&&table){box.addEventListener('input',filter);sel.addEventListener('change',filter);filter();}
})();
"""

__all__ = ["SCRIPT", "STYLE"]
